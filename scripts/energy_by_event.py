"""The thesis's experiment 'energy' (mjsusp.study.reproduce.run_experiment): CSV tables and PNG figures in a folder.

Usage: python scripts/energy_by_event.py OUT_DIR [--quick] [--scheduler ADDRESS]
"""

import sys

from mjsusp.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["experiment", "energy", "--out", *sys.argv[1:2], *sys.argv[2:]]))
