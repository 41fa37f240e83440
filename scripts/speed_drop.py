"""The experiment 'speed-drop' of §1.7/§2.9 in the complex model (mjsusp.study.reproduce.run_experiment): the
forward-speed drop and the engine energy on the rough road against a flat one, passive against active.
Writes speed_drop/speed_drop.csv, speed_drop/speed_drop.png and speed-drop.md into OUT_DIR.

Usage: python scripts/speed_drop.py OUT_DIR [--quick]
"""

import sys

from mjsusp.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["experiment", "speed-drop", "--out", *sys.argv[1:2], *sys.argv[2:]]))
