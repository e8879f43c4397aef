"""After the lift, put the object down: Language-Grasp's "pick it up and place it" robot task.

`place_held(ctx, robot, scene, place)` takes the referred object the fingers hold (a trial's
successful grasp) to `place` and lets go, with the teaching primitives' motions
(`sim_grasp.teaching.primitives`: carry above, lower, open, rise): friction only, nothing attached.

Places (`PLACES`), all outside the workspace the objects are laid out in, so a place never
lies under another object and the planner's view is the grasp trial's:
  tray   an open tray (`primitives.add_tray`) on the table's left, added when the trial starts;
         success = the object's centre over the tray's floor, its lowest point below the rim
  left   the table beside the workspace on the image's left (world +y); success = the
  right  object's centre within `primitives.PLACE_TOL` of the point, resting on the table
"""

from __future__ import annotations

from sim_grasp.robot.grasp_executor import TrialFailure
from sim_grasp.robot.motion import PlanningError
from sim_grasp.robot.panda import PandaBody
from sim_grasp.scenes.trial_scene import TrialScene
from sim_grasp.teaching.primitives import PrimitiveRunner, StepOutcome, add_tray

TRAY_ID = "tray"
TRAY_XY = (0.45, 0.34)  # m, world: left of the workspace (y ≤ 0.2 plus an object's radius)
TRAY_INNER_HALF = 0.06  # m
SIDE_XY = {"left": (0.45, 0.32), "right": (0.45, -0.32)}  # m, world
PLACES = (TRAY_ID, *SIDE_XY)


def check_place(place: str | None) -> str | None:
    """`place` if it is None or one of `PLACES`; `ValueError` naming them otherwise."""
    if place is not None and place not in PLACES:
        raise ValueError(f"unknown place {place!r}; known: {', '.join(PLACES)}")
    return place


def add_place(ctx, place: str | None) -> int | None:
    """Build what `place` needs in the scene (the tray); its body id, or None."""
    if check_place(place) != TRAY_ID:
        return None
    return add_tray(ctx.engine.client, TRAY_XY, inner_half=TRAY_INNER_HALF)


def place_held(ctx, robot: PandaBody, scene: TrialScene, place: str,
               tray: int | None = None) -> StepOutcome:
    """Put the held referred object at `place` (the tray body `tray` for ``tray``); the
    outcome is ``success``, ``misplaced`` or a planning failure (``ik_failed``, …)."""
    bodies = {o.id: b for o, b in zip(scene.world.objects, scene.bodies, strict=True)}
    oid = scene.world.objects[scene.target].id
    runner = PrimitiveRunner(ctx.engine, robot, ctx.kin, scene.camera, bodies)
    runner.holding = oid
    try:
        if check_place(place) == TRAY_ID:
            if tray is None:
                raise ValueError("place 'tray' needs the tray body (add_place)")
            runner.bodies[TRAY_ID] = tray
            return runner.put(oid, TRAY_ID, inside=True)
        return runner.place_at(oid, SIDE_XY[place], f"the table's {place} side")
    except (PlanningError, TrialFailure) as e:
        return StepOutcome(e.reason, e.detail)
