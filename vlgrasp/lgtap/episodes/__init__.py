"""Dynamic table-top episodes for LG-TAP: the table, the scripted person, the recorder and its frame
store, the episode reader, referring expressions over the truth, and scoring against it.
`python -m vlgrasp.lgtap.episodes` generates them."""
