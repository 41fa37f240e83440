"""The thesis's experiment 'ride-indices' (mjsusp.study.reproduce.run_experiment): CSV tables and PNG figures in a
folder.

Usage: python scripts/ride_indices.py OUT_DIR [--quick] [--scheduler ADDRESS]
"""

import sys

from mjsusp.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["experiment", "ride-indices", "--out", *sys.argv[1:2], *sys.argv[2:]]))
