"""Episodes: the one episode record, the runner, answer sources, offline evaluation, execution
scoring, re-enactment of SCOUT trials and the process pool they share. This is where the layers meet.
"""
