"""The experiments: the harness behind ``python -m mrta_opt.compare`` and its report, the fire
scenario's Tables 4 and 5, and the commands that fit the files in ``models/``."""
