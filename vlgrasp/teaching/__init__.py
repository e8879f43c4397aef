"""Run-time teaching: names recognised from appearance (`appearance`), categories, missing
objects and composite actions taught in dialogue, kept in a memory file (docs/design.md,
"Run-time teaching"). `build_teaching_session` makes a session; `vlgrasp teach` is its command.
"""
