"""Small shared pieces every system uses: the world model, geometry, box ops, atomic file io, safe
unpickling, numeric precision, and distributed metric reduction."""
