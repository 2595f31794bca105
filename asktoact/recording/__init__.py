"""Rerun recordings: the recorder (the one owner of entity paths, timelines and the blueprint)
and the viewer helpers (web server, native viewer, screenshots).
"""
