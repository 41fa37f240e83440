"""The ground floor: errors, run defaults, result files, progress lines, signals, the data folders.

Nothing here imports numpy, MuJoCo or another layer of the package (docs/design.md, section 2).
"""
