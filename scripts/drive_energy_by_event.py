"""The experiment 'drive-energy' (chapter 7 in the complex model, mjsusp.study.reproduce.run_experiment): where the
engine's energy goes in each event of the custom road, passive against active. Writes
drive_energy/drive_energy_by_event.csv, drive_energy/drive_energy_by_event.png and drive-energy.md into OUT_DIR.

Usage: python scripts/drive_energy_by_event.py OUT_DIR [--quick]
"""

import sys

from mjsusp.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["experiment", "drive-energy", "--out", *sys.argv[1:2], *sys.argv[2:]]))
