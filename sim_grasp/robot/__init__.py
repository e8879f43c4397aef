"""The simulated robot: one PyBullet client (engine), the Franka Panda (Pinocchio kinematics + its
PyBullet body), arm motions, an imperfect RGB-D camera model, and a wrist camera."""
