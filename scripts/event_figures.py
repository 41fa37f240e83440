"""The thesis's experiment 'figures' (mjsusp.study.reproduce.run_experiment): CSV tables and PNG figures in a folder.

Usage: python scripts/event_figures.py OUT_DIR [--quick] [--scheduler ADDRESS]
"""

import sys

from mjsusp.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["experiment", "figures", "--out", *sys.argv[1:2], *sys.argv[2:]]))
