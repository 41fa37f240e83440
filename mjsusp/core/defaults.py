"""The defaults of a run, in one place: :class:`mjsusp.sim.rollout.RunSpec` and the command line both take them, so
that a run scripted in Python and the same run asked of ``mjsusp simulate`` are the same run.

Kept free of imports, so that ``mjsusp --help`` needs neither numpy nor MuJoCo.
"""

MODES = ("linear", "limited", "nonlinear")
"""``linear``: the LQR's design plant at constant speed; ``limited``: that with tire lift-off and the design's
limits; ``nonlinear``: the complex model of chapter 4, the truck driving itself."""

CONTROLLER = "passive"
CARGO = 0.0  # kg
ROAD = "rough"
SPEED = 20.0  # m/s: set speed (cruise control in nonlinear mode, the constant speed otherwise)
DURATION = 180.0  # s: the rough road's length at 20 m/s is 3.6 km
MODE = "nonlinear"
SEED = None  # a generated road's seed; None means 0
DT = 0.001  # s: physics timestep (0.5-2 ms is right; docs/design.md, "Timestep")
LOG_RATE = 100.0  # Hz: trace rows per second
RENDER_DURATION = 10.0  # s: a video's default length (frames cost ~0.1-0.3 s each on a CPU)

VARIANTS = ("physical", "thesis")
"""Model variants: ``physical`` (derived from the equations of motion, the default) or ``thesis`` (the thesis's
own erroneous half car and cost, which reproduce its printed gain tables; ``mjsusp errata``)."""
VARIANT = "physical"

# Bounds on a run's size, so that no value asks for more than a machine holds (sized for 2 cores and 24 GiB).
# A constant-speed run keeps its road inputs and control offsets for every physics step (~150 B a step), every
# run keeps its trace at the log rate (up to ~60 columns of 8 B a row) and steps in chunks; measured at the
# bounds, the largest run holds about 1 GB. The modules that enforce them export them under the same names
# (mjsusp.sim.rollout, mjsusp.model.road, mjsusp.app.render).
MIN_DT = 1e-4  # s: a tenth of the default step; the stiffest mode (wheel hop, 16 Hz) needs nothing finer, and
# below it every simulated second costs over 10 000 steps
MAX_DT = 0.01  # s: the largest timestep accepted
STEP_HALVINGS = 3  # times at most a run whose energy ledger misses its bound is run again at half its step
# (mjsusp.sim.step_halving): 1 ms to 0.125 ms, where every lift-off and rough-road run measured closes within 2e-4
MAX_STEP_HALVINGS = 10  # the most a spec may ask for (1 ms / 2**10 is below MIN_DT: halving stops there)
MAX_STEPS = 5_000_000  # physics steps a run may take: 5000 s at 1 ms (28 times the thesis's 180 s runs); ~0.75 GB
# of per-step arrays and 1 min (constant speed) to 2.5 min (the driving truck) of stepping
MAX_TRACE_ROWS = 1_000_000  # rows of a trace: 10 000 s at 100 Hz; ~0.5 GB of rows, ~0.6 GB of trace.csv
MAX_SPEED = 40.0  # m/s (144 km/h): well above a loaded truck's top speed (governed at 90-110 km/h; the default
# engine's 2500 rpm cut-off in top gear is 38 m/s); at 40 m/s the ISO band's shortest wavelength (1/3 m) is
# 120 Hz, still 8 steps a period at 1 ms
MAX_ROAD_LENGTH = 100_000.0  # m: 2 M heights at 5 cm (16 MB; a generated road's FFT takes a few hundred MB):
# 42 min at 40 m/s, 83 min at 20 m/s
MAX_ROAD_POINTS = 2_000_000  # data rows of a road file: one every 5 cm over MAX_ROAD_LENGTH (finer than the grid
# it is resampled to gains nothing); ~0.3 GB while they are parsed
MAX_SWEEP_RUNS = 100_000  # runs of one sweep: each is checked, keyed and stored as a file of its own; 100 000
# complex-model runs of 60 s take about 8 h on two cores (0.27 s a run, 32 at a time: scripts/bench.py)
MAX_FPS = 240.0  # frames per second of video: what the fastest displays show (slow motion is --slowdown)
MAX_FRAMES = 36_000  # frames of a video: 20 min at 30 fps; at 0.1-0.3 s a frame on a CPU, 1-3 h of rendering

PLANTS = ("standard", "driving")
"""Design plants: ``standard``, the thesis's linear models (no heights); ``driving``, linearised about steady
cruise with the CG ``cg_above_hubs`` above the hubs, the complex model's truck (:mod:`mjsusp.design.linear`)."""

PLANT = "standard"
