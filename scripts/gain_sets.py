"""The thesis's experiment 'gain-sets' (mjsusp.study.reproduce.run_experiment): CSV tables and PNG figures in a folder.

Usage: python scripts/gain_sets.py OUT_DIR [--quick] [--scheduler ADDRESS]
"""

import sys

from mjsusp.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["experiment", "gain-sets", "--out", *sys.argv[1:2], *sys.argv[2:]]))
