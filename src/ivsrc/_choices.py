"""Choices and defaults the command line shows before anything heavy is loaded.

Each is defined here once, and the module that implements it imports it from
here, so that ``ivsrc --help`` builds its parser without numpy, SciPy or
Pinocchio (a cold ``ivsrc --help`` stays a fraction of a second). Ground
floor: this module imports nothing.
"""

from __future__ import annotations

__all__ = ["CONTROLLERS", "COMPARED", "BUDGETS", "COULOMB_VELOCITY", "DEFAULT_MARGIN",
           "DEFAULT_OBSERVER_BANDWIDTH", "OBSERVERS", "SWITCHING", "EXECUTORS", "FIGURE_DPI",
           "FIGURE_FORMATS",
           "INTEGRATORS", "PLANTS", "RECORD_FPS", "VELOCITY_SOURCES", "FRICTION_MODELS",
           "DEFAULT_FRICTION_MODEL", "VERIFY_DRAWS"]

#: Default regularization velocity ``v_c`` of Coulomb friction [rad/s] (the tanh law).
COULOMB_VELOCITY = 0.01
#: Laws of the Pinocchio plant's joint friction (:mod:`ivsrc.sim.dry_friction`):
#: dry friction as a constraint (exact stick and slip), or the regularised tanh.
FRICTION_MODELS = ("exact", "tanh")
#: The law a plant uses unless told otherwise.
DEFAULT_FRICTION_MODEL = "exact"
#: Velocity filter bandwidth of the filtered observer without one given [Hz].
DEFAULT_OBSERVER_BANDWIDTH = 20.0
#: The controllers a scenario or ``--controller`` can name (:mod:`ivsrc.control.registry`).
CONTROLLERS = ("ivsrc", "ismc", "smc", "pd", "ct", "tdc", "tdc-pred", "sta", "atde-smc")
#: What ``ivsrc compare`` runs unless told (``--controllers``).
COMPARED = ("ivsrc", "tdc", "tdc-pred", "sta", "atde-smc", "ismc")
#: The shared budgets of a comparison (``--budget``): equal peak torque, RMS torque or noise.
BUDGETS = ("peak", "rms", "noise")
#: The observers ``--observer`` can name.
OBSERVERS = ("tde", "filtered")
#: The switching laws ``--switching`` can name (:mod:`ivsrc.control.switching`).
SWITCHING = ("paper", "linear", "saturated")
#: Fraction of every limit :func:`ivsrc.analysis.feasibility.fit_surfaces` keeps free.
DEFAULT_MARGIN = 0.1
#: Executor kinds by name (:mod:`ivsrc.analysis.executors`).
EXECUTORS = ("serial", "process", "dask")
#: How long a Dask scheduler has to answer the handshake, and then to have a worker [s].
DASK_TIMEOUT = 10.0
#: MuJoCo integrators a plant may use (:mod:`ivsrc.sim.mujoco_plant`).
INTEGRATORS = ("rk4", "implicitfast")
#: The engines a command line can choose for the plant.
PLANTS = ("pinocchio", "mujoco")
#: How the drive obtains the velocity (:mod:`ivsrc.sim.joint_sensor`).
VELOCITY_SOURCES = ("measured", "difference")
#: Frame rate of a recording's animation [1/s] (``ivsrc simulate --record``).
RECORD_FPS = 30.0
#: Most frames one animation may have (an hour at 30 fps is 108 000).
MAX_FRAMES = 200_000
#: File formats of saved figures (:func:`ivsrc.viz.plots.save_figure`).
FIGURE_FORMATS = ("png", "svg", "pdf")
#: Resolution of saved raster figures [dots per inch].
FIGURE_DPI = 110
#: Random draws of the box a design is verified over (``ivsrc design --verify N``).
VERIFY_DRAWS = 200
