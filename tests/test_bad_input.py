"""Bad input, everywhere: one clear line (CLI, exit 2) or one IvsrcError (API), never a traceback.

Each case is a distinct bad input or call; the CLI cases check the exit
status, that stderr is one line (after argparse's usage line, for its own
errors) and that the line matches what the case names. ``tests/test_cli.py``
checks exit 3 (not settled, diverged) and the outputs' safety in detail.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import ivsrc
import ivsrc.model.robot
from ivsrc.analysis import sampled_loop
from ivsrc.analysis.executors import make_executor
from ivsrc.analysis.loop_design import design_for_loop
from ivsrc.analysis.verify import verify
from ivsrc.cli import main
from ivsrc.constants import PAPER_DELTA, PAPER_H, PAPER_KX1, PAPER_KX2, PAPER_TARGET

S = ["simulate", "--duration", "0.2"]
CLI = [
 # simulate: surfaces and gains
 (S + ["--pole", "-6"], "--pole must be > 0"),
 (S + ["--pole", "0"], "--pole must be > 0"),
 (S + ["--pole", "nan"], "--pole must be finite"),
 (S + ["--pole", "inf"], "--pole must be finite"),
 (S + ["--pole", "abc"], "invalid float value"),
 (S + ["--pole", "6", "6", "6"], r"--pole must have shape \(2,\)"),
 (S + ["--kx1", "-1"], "--kx1 must be >= 0"),
 (S + ["--controller", "pd", "--kx1", "5"], "--kx1 must be given with --controller ivsrc"),
 (S + ["--controller", "ct", "--switching", "linear"], "--switching must be given with"),
 (S + ["--kx1", "nan"], "--kx1 must be finite"),
 (S + ["--kx2", "-2"], "--kx2 must be >= 0"),
 (S + ["--controller", "pd", "--observer", "filtered"], "--observer must be left out with controller 'pd'"),
 (S + ["--controller", "nope"], "invalid choice"),
 (["simulate", "--scenario", "{tmp}/none.toml"], "--scenario must be an existing scenario file"),
 (["simulate", "--scenario", "{tmp}/garbage.urdf"], "--scenario must be a readable TOML or JSON scenario"),
 (["simulate", "--scenario", "{tmp}/bad.toml"], "scenario.nope must be one of robot"),
 (["simulate", "--scenario", "{tmp}/good.toml", "--kx1", "5"], "--kx1 must be left out with --scenario"),
 (S + ["--kx2", "1", "2", "3"], r"--kx2 must have shape \(2,\)"),
 (S + ["--delta", "-0.05"], "--delta must be > 0"),
 (S + ["--delta", "inf"], "--delta must be finite"),
 # sampling and duration
 (S + ["--h", "0"], "--h must be > 0"),
 (S + ["--h", "-1"], "--h must be > 0"),
 (S + ["--h", "nan"], "--h must be finite"),
 (S + ["--h", "inf"], "--h must be finite"),
 (S + ["--h", "10"], "--h must be < duration"),
 (S + ["--h", "1e-9"], "--duration must be <= 0.01 s at h = 1e-09 s"),
 (["simulate", "--duration", "0"], "--duration must be > 0"),
 (["simulate", "--duration", "-1"], "--duration must be > 0"),
 (["simulate", "--duration", "nan"], "--duration must be finite"),
 (["simulate", "--duration", "1e9"], "--duration must be <= 20000 s"),
 (S + ["--substeps", "0"], "--substeps must be an integer >= 1"),
 (S + ["--substeps", "-3"], "--substeps must be an integer >= 1"),
 (S + ["--substeps", "10000000"], "--substeps must be <="),
 (S + ["--substeps", "1.5"], "invalid int value"),
 (S + ["--gravity", "-1"], "--gravity must be >= 0"),
 (S + ["--gravity", "nan"], "--gravity must be finite"),
 # true arm
 (S + ["--mass-error", "-1"], "--mass-error must be > -1"),
 (S + ["--mass-error", "11"], "--mass-error must be <= 10"),
 (S + ["--mass-error", "nan"], "--mass-error must be finite"),
 (S + ["--payload", "-1"], "payload must be >= 0"),
 (S + ["--payload", "2e6"], "payload must be <= 1e\\+06"),
 (S + ["--payload-frame", "hand"], "--payload-frame must be a frame of the model"),
 (S + ["--payload-at", "5", "1"], r"--payload-at T must be in \(0, 0.2\)"),
 (S + ["--payload-at", "0", "1"], "--payload-at T must be > 0"),
 (S + ["--payload-at", "-1", "1"], "--payload-at T must be > 0"),
 (S + ["--payload-at", "nan", "1"], "--payload-at T must be finite"),
 (S + ["--payload-at", "0.1", "-1"], "--payload-at KG must be >= 0"),
 (S + ["--payload-at", "0.1", "1", "--payload-at", "0.1", "0"], "one change per time"),
 (S + ["--payload-at", "0.1"], "expected 2 arguments"),
 (S + ["--viscous", "-1"], "--viscous must be >= 0"),
 (S + ["--viscous", "nan"], "--viscous must be finite"),
 (S + ["--viscous", "1", "2", "3"], r"--viscous must have shape \(2,\)"),
 (S + ["--viscous", "2e6"], r"--viscous must be <= 1e\+06"),
 (S + ["--viscous", "1e5"],
  r"--viscous/--coulomb \(or the URDF's\) must be soft enough .*: a smaller viscous friction"),
 (S + ["--coulomb", "-0.1"], "--coulomb must be >= 0"),
 (S + ["--coulomb", "inf"], "--coulomb must be finite"),
 (S + ["--coulomb", "1", "--friction-model", "tanh", "--coulomb-velocity", "1e-9"],
  "must be soft enough .*or a larger coulomb_velocity"),
 (S + ["--nominal-friction", "1e30", "0"], r"--nominal-friction B must be <= 1e\+06"),
 (S + ["--nominal-friction", "0", "1e30"], r"--nominal-friction C must be <= 1e\+06"),
 (S + ["--coulomb", "1", "--coulomb-velocity", "0.1"],
  "--coulomb-velocity must be given with --friction-model tanh"),
 (S + ["--armature", "-1"], "--armature must be >= 0"),
 (S + ["--armature", "1", "2", "3"], r"--armature must have shape \(2,\)"),
 (S + ["--friction-model", "tanh", "--coulomb-velocity", "0"], "--coulomb-velocity must be > 0"),
 (S + ["--friction-model", "tanh", "--coulomb-velocity", "nan"], "--coulomb-velocity must be finite"),
 # sensor and observer
 (S + ["--encoder-counts", "0"], "--encoder-counts must be >= 1"),
 (S + ["--encoder-counts", "nan"], "--encoder-counts must be finite"),
 (S + ["--encoder-counts", "1", "2", "3"], r"--encoder-counts must have shape \(2,\)"),
 (S + ["--noise-q", "-1"], "--noise-q must be >= 0"),
 (S + ["--noise-q", "4"], "--noise-q must be <= 3.14159"),
 (S + ["--noise-q", "0", "0", "0"], r"--noise-q must have shape \(2,\)"),
 (S + ["--noise-v", "-1"], "--noise-v must be >= 0"),
 (S + ["--noise-v", "2e3"], "--noise-v must be <= 1000"),
 (S + ["--noise-v", "nan"], "--noise-v must be finite"),
 (S + ["--velocity", "guess"], "invalid choice"),
 (S + ["--velocity", "difference", "--noise-v", "0.1"], "--noise-v must be 0 with"),
 (S + ["--delay-samples", "-1"], "--delay-samples must be an integer >= 0"),
 (S + ["--delay-samples", "1000"], "--delay-samples must be < the run's 100 samples"),
 (S + ["--dropout", "1"], r"--dropout must be in \[0, 1\)"),
 (S + ["--dropout", "-0.1"], "--dropout must be >= 0"),
 (S + ["--dropout", "nan"], "--dropout must be finite"),
 (S + ["--dropout", "1.5"], "--dropout must be <= 1"),
 (S + ["--seed", "-1"], "--seed must be an integer >= 0"),
 (S + ["--seed", "x"], "invalid int value"),
 (S + ["--observer", "kalman"], "invalid choice"),
 (S + ["--observer-bandwidth", "5"], "--observer-bandwidth must be given with --observer"),
 (S + ["--disturbance-bandwidth", "5"], "--disturbance-bandwidth must be given with"),
 (S + ["--observer", "filtered", "--observer-bandwidth", "0"], "--observer-bandwidth must be > 0"),
 (S + ["--observer", "filtered", "--observer-bandwidth", "inf"], "--observer-bandwidth must be finite"),
 (S + ["--observer", "filtered", "--observer-bandwidth", "nan"], "--observer-bandwidth must be finite"),
 (S + ["--observer", "filtered", "--disturbance-bandwidth", "-1"], "--disturbance-bandwidth must be > 0"),
 # motion
 (S + ["--q0-deg", "10", "0", "0"], r"--q0-deg must have shape \(2,\)"),
 (S + ["--q0-deg", "10", "nan"], "--q0-deg must be finite"),
 (S + ["--target-deg", "90", "0", "0"], r"--target-deg must have shape \(2,\)"),
 (S + ["--target-deg", "90", "inf"], "--target-deg must be finite"),
 (S + ["--target-deg", "400", "0"], r"--target-deg must be inside joint joint1's URDF range \[-180, 180\]"),
 (S + ["--q0-deg", "0", "200"], r"--q0-deg must be inside joint joint2's URDF range"),
 (S + ["--robot", "panda", "--target-deg", "30"], r"panda_joint4's URDF range \[-176, -3.999\] \(at t = 0 s\), or --allow-outside-limits, got 30\.0$"),
 (S + ["--target-deg", "400", "0", "--allow-outside-limits"], "infeasible motion"),
 (["design", "--robot", "panda", "--target-deg", "400", "0", "0", "-100", "0", "100", "0"], "--target-deg must be inside joint panda_joint1"),
 (S + ["--via-deg", "10", "10"], "given with --segment-time S"),
 (S + ["--segment-time", "1"], "given with --via-deg"),
 (S + ["--via-deg", "10", "10", "--segment-time", "-1"], "--segment-time must be >= 1e-06"),
 (S + ["--via-deg", "10", "10", "--segment-time", "1", "--limits"], "left out with --limits"),
 (S + ["--via-deg", "10", "10", "--limits", "--max-acc", "0"], "--max-acc must be > 0"),
 (S + ["--via-deg", "10", "10", "--limits", "--max-jerk", "-1"], "--max-jerk must be > 0"),
 (S + ["--sine-deg", "nan"], "--sine-deg must be finite"),
 (S + ["--sine-deg", "5", "--sine-hz", "0"], "--sine-hz must be > 0"),
 # robot
 (S + ["--robot", "nope"], "robot must be a URDF path or one of"),
 (S + ["--robot", "/no/such.urdf"], "does not exist"),
 (S + ["--robot", "{tmp}/afolder"], "is not a file"),
 (S + ["--robot", "{tmp}/garbage.urdf"], "could not be parsed"),
 (S + ["--robot", "ur5", "--joints", "elbow"], "'elbow' is not in the model"),
 (S + ["--robot", "ur5", "--joints", "elbow_joint", "elbow_joint"], "distinct joint names"),
 (S + ["--robot", "ur5", "--joints", "elbow_joint", "shoulder_pan_joint", "--target-deg", "10", "20", "--kx1", "1", "2", "3"], "--kx1 must have shape"),
 (S + ["--robot", "{erd}/panda_description/urdf/panda.urdf", "--joints", "panda_finger_joint2"], "'panda_finger_joint2' mimics 'panda_finger_joint1'"),
 (S + ["--robot", "{erd}/icub_description/robots/icub.urdf"], "singular mass matrix"),
 (S + ["--robot", "{erd}/ur_description/urdf/ur3.urdf"], "No name given for the robot"),
 # limits
 (S + ["--torque-limit", "-1"], r"--torque-limit must be > 0 \[N m\]"),
 (S + ["--torque-limit", "0"], r"--torque-limit must be > 0"),
 (S + ["--torque-limit", "nan"], "--torque-limit must be finite"),
 (S + ["--torque-limit", "1", "2", "3"], r"--torque-limit must have shape \(2,\)"),
 (S + ["--torque-limit", "1", "--no-torque-limit"], "not allowed with argument"),
 (S + ["--torque-limit", "1"], "infeasible motion"),
 (S + ["--settle-tol", "0"], "--settle-tol must be > 0"),
 # outputs
 (S + ["--json", "/no/such/dir/x.json"], "--json must be a writable file path"),
 (S + ["--json", "{tmp}/afolder"], "is a folder, not a regular file"),
 (S + ["--json", "{tmp}/link.json"], "is a symbolic link"),
 (S + ["--json", "/dev/null"], "is a character device"),
 (S + ["--json", "/proc/x.json"], "--json must be a writable file path"),
 (S + ["--json", "{tmp}/same.out", "--record", "{tmp}/same.out"], "is the output --json"),
 (S + ["--robot", "{tmp}/mine.urdf", "--json", "{tmp}/mine.urdf"], "is the input --robot"),
 (S + ["--record", "/no/such/dir/r.html"], "--record must be a writable file path"),
 (S + ["--record", "{tmp}/r.html", "--fps", "0"], "--fps must be >= 1"),
 (S + ["--record", "{tmp}/r.html", "--fps", "1e6"], "--fps must be <= the sample rate"),
 (S + ["--record", "{tmp}/r.html", "--fps", "nan"], "--fps must be finite"),
 # design
 (["design", "--epsilon1-deg", "0"], "--epsilon1-deg must be > 0"),
 (["design", "--epsilon1-deg", "nan"], "--epsilon1-deg must be finite"),
 (["design", "--pole", "6", "7"], r"--pole must have shape \(1,\)"),
 (["design", "--fit-limits"], "--fit-limits must be used with --robot"),
 (["design", "--robot", "two_link", "--verify", "1000001"],
  "--verify must be an integer from 0 .* to 1000000, got 1000001"),
 (["design", "--robot", "two_link", "--verify", "-1"], "--verify must be an integer from 0"),
 (["design", "--robot", "two_link", "--max-torque-noise", "nan"],
  "--max-torque-noise must be finite"),
 (["design", "--robot", "two_link", "--max-torque-noise", "0"], "--max-torque-noise must be > 0"),
 (["design", "--robot", "two_link", "--max-torque-noise", "3", "--fit-limits"],
  "--max-torque-noise must be left out with --fit-limits"),
 (["design", "--robot", "two_link", "--executor", "process", "--workers", str(2**64)],
  "--workers must be an integer from 1 to 1024"),
 (["design", "--encoder-counts", "4096"], "--encoder-counts must be used with --robot"),
 (["design", "--observer", "filtered"], "--observer must be used with --robot"),
 (["design", "--viscous", "1"], "--viscous must be used with --robot"),
 (["design", "--bound", "loose"], "invalid choice"),
 (["design", "--robot", "two_link", "--armature", "0.1"], "--armature must be left out"),
 (["design", "--robot", "two_link", "--mass-uncertainty", "1", "2", "3"], r"--mass-uncertainty must have shape \(2,\)"),
 (["design", "--robot", "two_link", "--payload", "-1"], "payload must be >= 0"),
 (["design", "--robot", "two_link", "--viscous", "-1"], "--viscous must be >= 0"),
 (["design", "--robot", "two_link", "--margin", "1.5", "--fit-limits"], "margin"),
 (["design", "--robot", "two_link", "--samples", "-1"], "--samples must be an integer from 0 to 100000"),
 (["design", "--robot", "two_link", "--json", "{tmp}/afolder"], "is a folder"),
 (["design", "--robot", "two_link", "--h", "0"], "--h must be > 0"),
 # check
 (["check", "--epsilon1-deg", "0"], "--epsilon1-deg must be > 0"),
 (["check", "--coulomb", "-1"], "--coulomb must be >= 0"),
 (["check", "--h", "1e-9"], "--duration must be <="),
 (["check", "--json", "/dev/null"], "is a character device"),
 (["check", "--payload-at", "1", "1"], "unrecognized arguments"),
 # reproduce
 (["reproduce", "--out", ""], "--out must be a non-empty value"),
 (["reproduce", "--out", "{tmp}/garbage.urdf"], "is a file, not a folder"),
 (["reproduce", "--out", "/no/such/dir/out"], "is in a folder that does not exist"),
 (["reproduce"], "the following arguments are required: --out"),
 (["simulate", "--no-loop"], "--no-loop must be given with --record"),
 (["simulate", "--fps", "10"], "--fps must be given with --record"),
 (["reproduce", "--out", "{tmp}/r", "--dpi", "0"], "--dpi must be an integer from 10 to 1200, got 0"),
 (["reproduce", "--out", "{tmp}/r", "--format", "bmp"], "argument --format: invalid choice: 'bmp'"),
 (["bogus"], "invalid choice"),
]

R = ivsrc.load_robot("two_link")
SURF = ivsrc.surfaces_from_poles(6.0, 2)
E, P, T, SH = ivsrc.IvsrcError, ivsrc.ParameterError, ivsrc.PartError, ivsrc.ShapeError


def ctrl(**kw):
    return ivsrc.IVSRC(R, PAPER_TARGET, surfaces=SURF, **kw)


def plant(**kw):
    return ivsrc.PinocchioPlant(R, **kw)


def sim(**kw):
    args = dict(plant=plant(), controller=ctrl(), theta0=[0, 0], duration=0.1)
    args.update(kw)
    return ivsrc.simulate(**args)


def _twice_same_t():
    s = ivsrc.JointSensor(R, velocity="difference")
    s.measure(0.1, np.zeros(2), np.zeros(2))
    s.measure(0.1, np.zeros(2), np.zeros(2))


def _gain():
    return ivsrc.noise_gain(ivsrc.Scenario(), PAPER_TARGET)


SC = ivsrc.Scenario()


API = [
 # the design's real loop and its executors
 (lambda: design_for_loop(SC, ivsrc.UncertaintySet(mass_error=0.1), eps1=0.01,
                          max_torque_noise=-1.0), P, r"max_torque_noise must be > 0 \[N m\]"),
 (lambda: verify(SC, ivsrc.UncertaintySet(mass_error=0.1), eps1=0.01, max_torque_noise=np.nan),
  P, "max_torque_noise must be finite"),
 (lambda: make_executor("process", 10**9), P, "workers must be an integer from 1 to 1024"),
 # load_robot
 (lambda: ivsrc.load_robot(123), T, "robot must be a robot name"),
 (lambda: ivsrc.load_robot(None), T, "robot must be a robot name"),
 (lambda: ivsrc.load_robot("nope"), E, "robot must be a URDF path or one of"),
 (lambda: ivsrc.load_robot("panda", package_dirs="abc"), T, "package_dirs must be a list of folders"),
 (lambda: ivsrc.load_robot("panda", joints=[]), P, "non-empty list"),
 (lambda: ivsrc.load_robot("panda", joints=["x"]), E, "'x' is not in the model"),
 (lambda: ivsrc.load_robot("panda", joints=5), T, "joints must be a list of joint names"),
 (lambda: ivsrc.load_robot("two_link", gravity=-1), P, "gravity must be >= 0"),
 (lambda: ivsrc.load_robot("two_link", gravity="9.8"), P, "gravity must be a real number"),
 (lambda: ivsrc.load_robot("two_link", reference=[0]), SH, "reference must have shape"),
 # IVSRC
 (lambda: ivsrc.IVSRC("two_link", PAPER_TARGET, surfaces=SURF), T, "robot must be an ivsrc.Robot"),
 (lambda: ivsrc.IVSRC(R, PAPER_TARGET, surfaces=[]), E, "surfaces"),
 (lambda: ivsrc.IVSRC(R, PAPER_TARGET, surfaces="abc"), E, "surfaces"),
 (lambda: ctrl(kx1="20"), P, r"kx1 must be an array of 2 real numbers \[1/s\], not text"),
 (lambda: ctrl(h="PAPER_H"), P, "h must be a real number"),
 (lambda: ctrl(kx1=-1), P, "kx1 must be >= 0"),
 (lambda: ctrl(observer=ivsrc.TimeDelayObserver(R.model, 0.001)), P, "observer must be one for the controller's h = 0.002 s"),
 (lambda: ctrl(kx2=[1, 2, 3]), SH, "kx2 must have shape"),
 (lambda: ctrl(delta=float("nan")), P, "delta must be finite"),
 (lambda: ctrl(h=0), P, "h must be > 0"),
 (lambda: ctrl(observer="tde"), T, "observer must be an ivsrc.Observer"),
 (lambda: ctrl(nominal="x"), T, "nominal must be an ivsrc.ParameterSet"),
 (lambda: ctrl(on_bad_sample="skip"), P, "on_bad_sample must be 'raise' or 'hold'"),
 (lambda: ctrl(frozen_inertia_at=[0]), SH, "frozen_inertia_at must have shape"),
 (lambda: ivsrc.IVSRC(R, [1.0], surfaces=SURF), SH, "target|qd"),
 (lambda: ivsrc.IVSRC(R, [1.0, float("nan")], surfaces=SURF), P, "finite"),
 (lambda: ctrl().step(0.0, np.zeros(2), np.zeros(2)), ivsrc.StateError, "must come after reset"),
 (lambda: ctrl().reset(np.zeros(3), np.zeros(2)), SH, "q0 must have shape"),
 (lambda: ctrl().reset(np.zeros(2), np.full(2, np.nan)), P, "v0 must be finite"),
 # surfaces
 (lambda: ivsrc.surfaces_from_poles(6, 0), P, "n must be an integer >= 1"),
 (lambda: ivsrc.surfaces_from_poles(-6, 2), P, "pole must be > 0"),
 (lambda: ivsrc.surfaces_from_poles("6", 2), P, "pole must be an array of 2 real numbers"),
 (lambda: ivsrc.surfaces_from_poles(6, 2.5), P, "n must be an integer >= 1"),
 (lambda: ivsrc.IntegralSlidingSurface(kp=-1, ki=1), E, "Hurwitz|kp"),
 (lambda: ivsrc.IntegralSlidingSurface.from_double_pole(0), P, "pole|> 0"),
 # plant and parts
 (lambda: ivsrc.PinocchioPlant(R, "x"), T, "parameters must be an ivsrc.ParameterSet"),
 (lambda: ivsrc.PinocchioPlant("two_link"), T, "robot must be an ivsrc.Robot"),
 (lambda: plant(coulomb_velocity=0), P, "coulomb_velocity must be > 0"),
 (lambda: plant(coulomb_velocity="1"), P, "coulomb_velocity must be a real number"),
 (lambda: sim(controller=None), T, "controller must be an ivsrc.Controller"),
 (lambda: sim(plant=None), T, "plant must be an ivsrc.Plant"),
 (lambda: sim(sensor="perfect"), T, "sensor must be an ivsrc.Sensor"),
 (lambda: sim(actuator=3.0), T, "actuator must be an ivsrc.Actuator"),
 (lambda: sim(theta0=[0]), SH, "theta0 must have shape"),
 (lambda: sim(duration=-1), P, "duration must be > 0"),
 (lambda: sim(duration=1e9), P, "duration must be <="),
 (lambda: sim(substeps=0), P, "substeps must be an integer >= 1"),
 (lambda: sim(substeps=True), P, "substeps must be an integer >= 1"),
 (lambda: sim(v0=[np.inf, 0]), P, "v0 must be finite"),
 (lambda: sim(duration=0.001), P, "h must be < duration"),
 # parameters
 (lambda: ivsrc.ParameterSet(mass_scale=0), P, "mass_scale must be > 0"),
 (lambda: ivsrc.ParameterSet(mass_scale=20), P, "mass_scale must be <= 11"),
 (lambda: ivsrc.ParameterSet(payloads=[3]), P, "payloads must be a sequence of Payload"),
 (lambda: ivsrc.ParameterSet(link_scales={"x": -1}), P, "link_scales"),
 (lambda: ivsrc.ParameterSet(viscous=-1), P, "viscous must be >= 0"),
 (lambda: ivsrc.ParameterSet(coulomb="1"), P, "coulomb must be None, a number"),
 (lambda: ivsrc.ParameterSet(armature=[1, np.nan]), P, "armature must be finite"),
 (lambda: ivsrc.ParameterSet(viscous=2e6), P, "viscous must be <= 1e\\+06"),
 (lambda: ivsrc.ParameterSet.from_errors(mass_error=11), P, "mass_error must be <= 10"),
 (lambda: ivsrc.ParameterSet.from_errors(payload=-1), P, "payload must be >= 0"),
 (lambda: ivsrc.Payload(-1.0), P, "payload mass must be >= 0"),
 (lambda: ivsrc.Payload(1.0, offset=(0, 0)), SH, "payload offset must have shape"),
 (lambda: ivsrc.build_model(R, ivsrc.ParameterSet(viscous=(1, 2, 3))), SH, "viscous must have shape"),
 (lambda: ivsrc.build_model(R, ivsrc.ParameterSet(payloads=(ivsrc.Payload(1.0, "nosuch"),))), P, "payload frame"),
 (lambda: ivsrc.UncertaintySet(mass_error=(0.2, 0.1)), P, "low <= high"),
 (lambda: ivsrc.UncertaintySet(payload=-1), P, "payload must be >= 0"),
 (lambda: ivsrc.UncertaintySet(coulomb=-1), P, "coulomb must be >= 0"),
 # sensors
 (lambda: ivsrc.JointSensor("two_link"), T, "robot must be an ivsrc.Robot"),
 (lambda: ivsrc.JointSensor(R, counts=0), P, "counts must be >= 1"),
 (lambda: ivsrc.JointSensor(R, counts="4096"), P, "counts must be an array of 2 real numbers, not text"),
 (lambda: ivsrc.JointSensor(R, noise_q=4.0), P, "noise_q must be <= 3.14159"),
 (lambda: ivsrc.JointSensor(R, velocity="estimated"), P, "velocity must be 'measured' or 'difference'"),
 (lambda: ivsrc.JointSensor(R, dropout="0.1"), P, "dropout must be a real number"),
 (lambda: ivsrc.JointSensor(R, delay_samples=-1), P, "delay_samples must be an integer >= 0"),
 (lambda: ivsrc.JointSensor(R, seed=1.5), P, "seed must be an integer >= 0"),
 (lambda: ivsrc.JointSensor(R).measure(0.0, np.zeros(5), np.zeros(2)), SH, "q, v must have shape"),
 (lambda: _twice_same_t(), P, "t must be > the previous sample"),
 # observers
 (lambda: ivsrc.TimeDelayObserver(None, PAPER_H), T, "nominal must be a pinocchio.Model"),
 (lambda: ivsrc.FilteredTimeDelayObserver(None, PAPER_H, 20), T, "nominal must be a pinocchio.Model"),
 (lambda: ivsrc.FilteredTimeDelayObserver(R.model, PAPER_H, 0), P, "bandwidth must be > 0"),
 (lambda: ivsrc.FilteredTimeDelayObserver(R.model, PAPER_H, "20"), P, "bandwidth must be a real number"),
 (lambda: ivsrc.FilteredTimeDelayObserver(R.model, 0), P, "h must be > 0"),
 (lambda: ivsrc.FilteredTimeDelayObserver(R.model, PAPER_H).reset(np.zeros(3), np.zeros(3)), SH, "q0 must have shape"),
 # switched plant
 (lambda: ivsrc.SwitchedPlant(None), P, "phases must be a list"),
 (lambda: ivsrc.SwitchedPlant([]), P, "at least one"),
 (lambda: ivsrc.SwitchedPlant([(0.0, "p")]), T, r"phases\[0\] plant must be an ivsrc.Plant"),
 (lambda: ivsrc.SwitchedPlant([(0.5, plant())]), P, r"phases\[0\] time must be 0"),
 (lambda: ivsrc.SwitchedPlant([(0.0, plant()), (0.0, plant())]), P, "increasing order"),
 (lambda: ivsrc.SwitchedPlant([(0.0, plant()), (1.0, ivsrc.PinocchioPlant(ivsrc.load_robot("ur5")))]), P, "one robot"),
 # noise gain
 (lambda: ivsrc.noise_gain(None, [0, 0]), T, "scenario must be an ivsrc.Scenario"),
 (lambda: ivsrc.noise_gain(SC, [0]), SH, "theta must have shape"),
 (lambda: ivsrc.JointSensorSpec(velocity="x"), P, "sensor.velocity must be 'measured'"),
 (lambda: _gain().torque_noise(noise_q=1e300), P, "noise must be small enough"),
 (lambda: _gain().torque_noise(noise_v=-1), P, "noise_v must be >= 0"),
 # scenarios and their parts
 (lambda: ivsrc.Scenario(robot="two_link"), T, "robot must be an ivsrc.RobotSpec"),
 (lambda: ivsrc.Scenario(controller="ivsrc"), T, "controller must be an ivsrc ControllerSpec"),
 (lambda: ivsrc.Scenario(observer=ivsrc.TimeDelayObserver(R.model, PAPER_H)), T, "observer must be an ivsrc ObserverSpec"),
 (lambda: ivsrc.Scenario(sensor=None), T, "sensor must be an ivsrc SensorSpec"),
 (lambda: ivsrc.Scenario(truth=3), T, "truth must be an ivsrc.ParameterSet or ParameterSchedule"),
 (lambda: ivsrc.Scenario(h=0), P, "h must be > 0"),
 (lambda: ivsrc.Scenario(seed=-1), P, "seed must be an integer >= 0"),
 (lambda: ivsrc.Scenario(paths="here"), T, "paths must be a list of folders"),
 (lambda: ivsrc.Scenario(robot=ivsrc.RobotSpec("panda")).build(), E, "reference is needed: panda has no default motion"),
 (lambda: ivsrc.Scenario(theta0=(0.0,)).build(), SH, "theta0 must have shape"),
 (lambda: ivsrc.Scenario.from_dict({"nope": 1}), P, "scenario.nope must be one of robot"),
 (lambda: ivsrc.Scenario.from_dict({"controller": {"kind": "nope"}}), P, "controller.kind must be one of"),
 (lambda: ivsrc.Scenario.from_dict({"controller": {"kind": "ivsrc", "kx9": 1}}), P, "controller must be the fields of IVSRCSpec"),
 (lambda: ivsrc.Scenario.from_dict({"plant": {"kind": "no_such_module:Plant"}}), P, "an importable module:attribute"),
 (lambda: ivsrc.Scenario.from_dict({"plant": {"kind": "ivsrc:IVSRCSpec"}}), T, "plant.kind must be a plant"),
 (lambda: ivsrc.Scenario(reference=ivsrc.FunctionReference(lambda t: ([0, 0], [0, 0], [0, 0]), 2)).to_dict(), P, "reference.fn must be what a scenario file can hold"),
 (lambda: ivsrc.IVSRCSpec(kx1=-1), P, "controller.kx1 must be >= 0"),
 (lambda: ivsrc.IVSRCSpec(poles=0), P, "controller.poles must be > 0"),
 (lambda: ivsrc.IVSRCSpec(switching="bang"), P, "switching must be 'paper' or 'linear'"),
 (lambda: ivsrc.IVSRCSpec(switching=3), T, "controller.switching must be a switching law"),
 (lambda: ivsrc.controller_spec("nope"), P, "controller must be one of ivsrc"),
 (lambda: ivsrc.controller_spec("pd", kx1=1), P, "settings that PDSpec has"),
 (lambda: ivsrc.FilteredObserverSpec(bandwidth=0), P, "observer.bandwidth must be > 0"),
 (lambda: ivsrc.TorqueLimitSpec(limit=-1), P, "actuator.limit must be > 0"),
 (lambda: ivsrc.MujocoPlantSpec(mjcf=3), T, "plant.mjcf must be an MJCF file's path"),
 (lambda: ivsrc.PinocchioPlantSpec(coulomb_velocity=0), P, "plant.coulomb_velocity must be > 0"),
 (lambda: ivsrc.JointSensorSpec(delay_samples=-1), P, "sensor.delay_samples must be an integer >= 0"),
 (lambda: ivsrc.ParameterSchedule(()), P, "truth.phases must be a non-empty list"),
 (lambda: ivsrc.ParameterSchedule(((1.0, ivsrc.ParameterSet()),)), P, "start times from 0"),
 (lambda: ivsrc.RobotSpec(name=3), T, "robot.name must be a robot name"),
 (lambda: ivsrc.RobotSpec(joints="joint1"), T, "robot.joints must be a list of names"),
 (lambda: ivsrc.register_robot("two_link", R.urdf_path), P, "name must be not a built-in name"),
 (lambda: ivsrc.register_robot("mine", "/no/such.urdf"), P, "urdf must be an existing file"),
 # design and feasibility
 (lambda: ivsrc.design(SC, eps1=0), P, "eps1 must be > 0"),
 (lambda: ivsrc.design(SC, eps1=0.01, bound="loose"), P, "bound must be"),
 (lambda: ivsrc.design(SC, eps1=0.01, uncertainty="box"), T, "uncertainty must be an ivsrc.UncertaintySet"),
 (lambda: ivsrc.design(ivsrc.Scenario(controller=ivsrc.CTSpec()), eps1=0.01), P, "controller must be ivsrc"),
 (lambda: ivsrc.check_feasibility(ivsrc.Scenario(h=1e-9)), P, "duration must be <="),
 (lambda: ivsrc.check_feasibility(ivsrc.Scenario(actuator=ivsrc.TorqueLimitSpec((1.0, 2.0, 3.0)))), SH, "actuator.limit must have shape"),
 (lambda: ivsrc.check_feasibility(SC, eps1=-1), P, "eps1 must be > 0"),
 (lambda: ivsrc.fit_surfaces(SC, margin=2), P, "margin must be <= 0.999"),
 (lambda: ivsrc.TorqueLimit([-1, 1]), P, "must be > 0"),
 # sampled loop
 (lambda: sampled_loop.boundary(-1.0, 0.001, 12, 36), P, "rho must be > 0"),
 (lambda: sampled_loop.boundary(1.0, 0.0, 12, 36), P, "h must be > 0"),
 (lambda: sampled_loop.boundary(1.0, 0.001, 12, 36, delay=1.5), P, "delay must be an integer in"),
 (lambda: sampled_loop.boundary(1.0, 0.001, 12, 36, delay=9), P, "delay must be an integer in"),
 (lambda: sampled_loop.boundary_over(1.2, 1.0, 0.001, 12, 36), P, "rho_max must be >= rho_min"),
 (lambda: sampled_loop.loop_matrix([[1, 0]], 12, 36, 100, 0.001), P, "p must be rho"),
 (lambda: sampled_loop.loop_matrix(1.0, [12, 1], 36, 100, 0.001), SH, "kp must have shape"),
 (lambda: sampled_loop.loop_matrix(1.0, 12, 36, -1, 0.001), P, "ks must be >= 0"),
 (lambda: sampled_loop.sampled_eta(PAPER_KX1, PAPER_KX2, PAPER_DELTA, -1, 0.001), P, "N must be >= 0"),
 (lambda: sampled_loop.sampled_eta(PAPER_KX1, PAPER_KX2, PAPER_DELTA, 5, "1ms"), P, "h must be a real number"),
 (lambda: sampled_loop.flip_amplitude(PAPER_KX1, PAPER_KX2, 0.0, 1.0, 0.001, 12), P, "delta must be > 0"),
 (lambda: ivsrc.sampled_loop_check(SURF, PAPER_KX1, PAPER_KX2, PAPER_DELTA, PAPER_H, rho=(0.5, 0.0)), P, "rho must be > 0"),
 (lambda: ivsrc.sampled_loop_check(SURF[0], PAPER_KX1, PAPER_KX2, PAPER_DELTA, PAPER_H), T, "surfaces must be a list of IntegralSlidingSurface"),
 (lambda: ivsrc.sampled_loop_check(SURF, [20, 1, 2], PAPER_KX2, PAPER_DELTA, PAPER_H), SH, "kx1 must have shape"),
 # an integer past float's range, and sizes that would allocate gigabytes
 (lambda: ivsrc.QuinticReference([0.0, 10**5000], [[0, 0], [1, 1]]), P, "times must be"),
 (lambda: ivsrc.SineReference([10**5000, 1.0], 1.0), P, "amplitude must be"),
 (lambda: ivsrc.TorqueLimit([10**5000, 1.0]), P, "torque_limit must be an array of .* finite numbers"),
 (lambda: ivsrc.TorqueLimit(5.0, n=10**5000), P, "n must be an integer from 1 to 1000, got an integer of 16610 bits"),
 (lambda: ivsrc.TorqueLimit(5.0, n=10**9), P, "n must be an integer from 1 to 1000, got 1000000000"),
 (lambda: ivsrc.JointSensor(R, counts=10**5000), P, "counts must be"),
 (lambda: ivsrc.ParameterSchedule(tuple((0.001 * i, ivsrc.ParameterSet()) for i in range(1001))), P, "truth.phases must be at most 1000 phases"),
]


V = ["simulate", "--duration", "0.2", "--via-deg", "10", "10"]
D = ["design", "--robot", "two_link"]
#: The second round of hardening (issue 28): flags named as typed, sizes bounded before any
#: work, a scenario file's own keys named, references that would overflow or vanish refused.
CLI2 = [
 (S + ["--settle-tol", "-1"], r"^ivsrc: error: --settle-tol must be > 0 \[deg\], got -1.0$"),
 (S + ["--settle-tol", "1", "-2"], r"--settle-tol must be > 0 \[deg\], got -2.0"),
 (S + ["--settle-tol", "nan"], r"--settle-tol must be finite \[deg\]"),
 (S + ["--payload", "1", "--payload-at", "0.1", "1e9"], r"--payload-at KG must be <= 1e\+06"),
 (S + ["--payload", "1", "--payload-at", "0.1", "nan"], "--payload-at KG must be finite"),
 (S + ["--payload", "1", "--payload-at", "0.1", "inf"], "--payload-at KG must be finite"),
 (S + ["--payload", "1", "--payload-at", "nan", "1"], "--payload-at T must be finite"),
 (S + ["--encoder-counts", "1.5"], "--encoder-counts must be an integer"),
 (S + ["--encoder-counts", "1e30"], "--encoder-counts must be an integer from 1 to"),
 (S + ["--dropout", "2"], "--dropout must be <= 1"),
 (S + ["--plant", "mujoco", "--mjcf", "{tmp}/broken.xml"], "^ivsrc: error: --mjcf MJCF '.*broken.xml' could not be parsed"),
 (["simulate", "--mjcf", "{tmp}/broken.xml", "--duration", "0.2"], "--mjcf MJCF .* could not be parsed"),
 (S + ["--robot", "{tmp}/broken.xml"], "--robot MJCF .* could not be parsed"),
 (D + ["--mjcf", "{tmp}/broken.xml"], "--mjcf MJCF .* could not be parsed"),
 (["design", "--mjcf", "{tmp}/broken.xml"], "--mjcf MJCF .* could not be parsed"),
 (V + ["--segment-time", "1e-300"], r"--segment-time must be >= 1e-06 \[s\], got 1e-300"),
 (V + ["--segment-time", "1e300"], r"--segment-time must be <= 500000 \[s\], got 1e\+300"),
 (V + ["--segment-time", "0"], r"--segment-time must be >= 1e-06"),
 (V + ["--segment-time", "nan"], "--segment-time must be finite"),
 (V + ["--segment-time", "inf"], "--segment-time must be finite"),
 (V + ["--segment-time", "1e-7"], r"--segment-time must be >= 1e-06"),
 (["simulate", "--duration", "20000", "--record", "{tmp}/r.html"], "--fps must be <= 10 1/s for 20000 s"),
 (["simulate", "--duration", "100", "--record", "{tmp}/r.html", "--fps", "2500"], "--fps must be <= the sample rate"),
 (["simulate", "--duration", "5000", "--record", "{tmp}/r.html", "--fps", "50"], r"--fps must be <= 40 1/s for 5000 s \(at most 200000 frames"),
 (D + ["--samples", "1000000000"], "--samples must be an integer from 0 to 100000, got 1000000000"),
 (D + ["--samples", "100001"], "--samples must be an integer from 0 to 100000"),
 (D + ["--delay-samples", "99"], "--delay-samples must be at most 4"),
 (D + ["--delay-samples", "-1"], "--delay-samples must be"),
 (D + ["--verify", "100000000"], "--verify must be an integer from 0"),
 (["design", "--samples", "5"], "--samples must be used with --robot"),
 (["simulate", "--scenario", "{tmp}/pole.toml"], r"^ivsrc: error: the scenario's controller.poles must be > 0, got -6.0$"),
 (["simulate", "--scenario", "{tmp}/kx1.toml"], "the scenario's controller.kx1 must be >= 0"),
 (["simulate", "--scenario", "{tmp}/nan.toml"], "the scenario's controller.kx2 must be finite"),
 (["simulate", "--scenario", "{tmp}/text.toml"], "the scenario's controller.delta must be"),
 (["simulate", "--scenario", "{tmp}/counts.toml"], "the scenario's sensor.counts must be an integer"),
 (["simulate", "--scenario", "{tmp}/noise.toml"], "the scenario's sensor.noise_q must be >= 0"),
 (["simulate", "--scenario", "{tmp}/limit.toml"], "the scenario's actuator.limit must be > 0"),
 (["simulate", "--scenario", "{tmp}/duration.toml"], "the scenario's duration must be > 0"),
 (["simulate", "--scenario", "{tmp}/h.toml"], "the scenario's h must be > 0"),
 (["simulate", "--scenario", "{tmp}/settle.toml"], "the scenario's settle_tolerance must be"),
 (["check", "--scenario", "{tmp}/pole.toml"], "the scenario's controller.poles must be > 0"),
 (["design", "--scenario", "{tmp}/pole.toml"], "the scenario's controller.poles must be > 0"),
 (["compare", "--scenario", "{tmp}/pole.toml"], "the scenario's controller.poles must be > 0"),
 (["compare", "--duration", "0.2", "--out", "/proc/ivsrc-out"], "^ivsrc: error: --out must be a writable folder, '/proc/ivsrc-out' is in a folder that is not writable"),
 (["sweep", "--duration", "0.2", "--mass-uncertainty", "0.1", "--draws", "2", "--out", "/proc/ivsrc-out"], "--out must be a writable folder, '/proc/ivsrc-out'"),
 (["design", "--robot", "two_link", "--executor", "dask", "--dask", ""], "--dask must be a non-empty value"),
 (["compare", "--duration", "0.2", "--executor", "dask", "--dask", "ucx://127.0.0.1:1"], "--dask must be .*the scheme 'ucx' is not supported"),
 (["design", "--robot", "two_link", "--executor", "dask", "--dask-timeout", "3"], "--dask-timeout must be given with --dask"),
 # found by an independent fuzz of this round
 (S + ["--mjcf", ""], "^ivsrc: error: --mjcf must be a non-empty value, got ''$"),
 (["simulate", "--scenario", ""], "--scenario must be a non-empty value"),
 (S + ["--json", " "], "--json must be a non-empty value"),
 (S + ["--joints", ""], "--joints must be a non-empty value"),
 (S + ["--settle-tol", "1e300"], r"--settle-tol must be <= 360 \[deg\]"),
 (S + ["--record", "{tmp}/r.html", "--fps", "1e-9"], r"--fps must be >= 1 \[1/s\]"),
 (S + ["--payload", "1", *[x for i in range(1000) for x in ("--payload-at", f"{0.0001 * (i + 1):.4f}", "1")]], "--payload-at must be given at most 999 times"),
 (["simulate", "--scenario", "{tmp}/phases.toml"], r"truth.phases must be at most 1000 phases"),
 (["simulate", "--scenario", "{tmp}/nominal.toml"], "^ivsrc: error: mass_scale must be > 0"),
 (["simulate", "--scenario", "{tmp}/friction.toml"], "^ivsrc: error: plant.friction_model must be 'exact' or 'tanh'"),
 (["simulate", "--scenario", "{tmp}/delay.toml"], "the scenario's sensor.delay_samples must be < the run's 1500 samples"),
 (["simulate", "--scenario", "{tmp}/gravity.toml"], "^ivsrc: error: robot.gravity must be a real number"),
 (["simulate", "--scenario", "{tmp}/viscous.toml"], r"^ivsrc: error: viscous must be >= 0 \[N m s/rad\]"),
 (S + ["--robot", "{tmp}/deep.xml"], "--robot MJCF .* nests elements over 512 deep"),
 (["sweep", "--mass-uncertainty", "0.1", "--executor", "dask", "--dask", "tcp://127.0.0.1:" + "9" * 5000, "--out", "{tmp}/never"], "--dask must be .*a port from 1 to 65535"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A folder with a symlink, a garbage URDF, a sub-folder and a copy of two_link.urdf."""
    tmp = tmp_path_factory.mktemp("bad")
    (tmp / "link.json").symlink_to(tmp / "nowhere")
    (tmp / "garbage.urdf").write_text("not xml")
    (tmp / "afolder").mkdir()
    (tmp / "mine.urdf").write_text(R.urdf_path.read_text())
    (tmp / "bad.toml").write_text("nope = 1\n")
    (tmp / "good.toml").write_text("h = 0.002\n")
    (tmp / "broken.xml").write_text("<mujoco><worldbody\n")
    for name, table in (("pole", "poles = -6.0"), ("kx1", "kx1 = -1.0"), ("nan", "kx2 = nan"),
                        ("text", 'delta = "wide"')):
        (tmp / f"{name}.toml").write_text(f'[controller]\nkind = "ivsrc"\n{table}\n')
    (tmp / "counts.toml").write_text('[sensor]\nkind = "joint"\ncounts = 1.5\n')
    (tmp / "noise.toml").write_text('[sensor]\nkind = "joint"\nnoise_q = -1.0\n')
    (tmp / "limit.toml").write_text('[actuator]\nkind = "torque_limit"\nlimit = [-1.0, 2.0]\n')
    (tmp / "duration.toml").write_text("duration = -1.0\n")
    (tmp / "h.toml").write_text("h = 0.0\n")
    (tmp / "settle.toml").write_text("settle_tolerance = [-0.01, 0.01]\n")
    (tmp / "phases.toml").write_text("[truth]\n" + "".join(
        f"[[truth.phases]]\ntime = {i * 0.001}\n" for i in range(1001)))
    (tmp / "nominal.toml").write_text("[nominal]\nmass_scale = -1.0\n")
    (tmp / "friction.toml").write_text('[plant]\nkind = "pinocchio"\nfriction_model = "nope"\n')
    (tmp / "delay.toml").write_text('[sensor]\nkind = "joint"\ndelay_samples = 99999\n')
    (tmp / "gravity.toml").write_text('[robot]\nname = "two_link"\ngravity = "x"\n')
    (tmp / "viscous.toml").write_text("[truth]\nviscous = -1.0\n")
    (tmp / "deep.xml").write_text("<mujoco>" + "<body>" * 600 + "</body>" * 600 + "</mujoco>")
    return tmp


def test_there_are_over_120_cli_and_80_api_cases():
    """The issue's count: at least 120 distinct bad CLI inputs and 80 bad API calls."""
    assert len({tuple(a) for a, _ in CLI}) == len(CLI) >= 120
    assert len(API) >= 80


def _cases(cases: list[tuple[list[str], str]]) -> list:
    """The cases as parameters, those reading a scenario file slow but FAST_SCENARIO_CASES.

    Such a case costs about 0.9 s under coverage: the CLI builds its parser once per flag of
    the file (ivsrc._parser.defaults) to see which flags were given.
    """
    def slow(argv: list[str]) -> bool:
        return (" ".join(argv) not in FAST_SCENARIO_CASES and "--scenario" in argv
                and argv[argv.index("--scenario") + 1].startswith("{tmp}/"))

    return [pytest.param(argv, message, id=" ".join(argv)[:60],
                         marks=pytest.mark.slow if slow(argv) else ()) for argv, message in cases]


#: A default run's cases that read a scenario file: one of each round.
FAST_SCENARIO_CASES = ("simulate --scenario {tmp}/bad.toml", "simulate --scenario {tmp}/pole.toml")


@pytest.mark.parametrize("argv, message", _cases(CLI))
def test_bad_cli_input_exits_2_with_one_line(files, argv, message, capsys):
    """Exit 2, stderr one line (or argparse's usage and one line) matching the message."""
    before = {p.name: p.read_bytes() if p.is_file() and not p.is_symlink() else None
              for p in files.iterdir()}
    erd = ivsrc.model.robot.example_robot_data_dir() / "example-robot-data" / "robots"
    argv = [a.replace("{tmp}", str(files)).replace("{erd}", str(erd)) for a in argv]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2, lines
    assert len(lines) == 1 or (len(lines) == 2 and lines[0].startswith("usage:")), lines
    assert re.search(message, lines[-1]), lines[-1]
    after = {p.name: p.read_bytes() if p.is_file() and not p.is_symlink() else None
             for p in files.iterdir()}
    assert after == before  # nothing written, replaced or left half-written


@pytest.mark.parametrize("argv, message", _cases(CLI2))
def test_bad_cli_input_of_the_second_round_exits_2_with_one_line(files, argv, message, capsys):
    """Exit 2 before any work, stderr one line that names the flag (or file key) as typed."""
    test_bad_cli_input_exits_2_with_one_line(files, argv, message, capsys)


def test_the_second_round_has_distinct_cases():
    """Every second-round case is a distinct command line, none already in the first round."""
    assert len({tuple(a) for a, _ in CLI2}) == len(CLI2)
    assert not {tuple(a) for a, _ in CLI2} & {tuple(a) for a, _ in CLI}


@pytest.mark.parametrize("index", range(len(API)))
def test_bad_api_call_raises_the_packages_error(index):
    """Every bad call raises the named IvsrcError subclass, its message naming the argument."""
    call, error, message = API[index]
    with pytest.raises(error, match=message):
        call()


URDFS = sorted((ivsrc.model.robot.example_robot_data_dir() / "example-robot-data" / "robots")
               .rglob("*.urdf"))

#: A default run's URDFs, one of each outcome: refused at load, a target outside the range, an
#: infeasible motion, not settled, a floating base. The others are slow.
FAST_URDFS = ("ur3.urdf", "panda.urdf", "TwoDofs.urdf", "ur5_robot.urdf", "solo12.urdf")


@pytest.mark.parametrize("urdf", [pytest.param(p, id=p.name, marks=() if p.name in FAST_URDFS
                                               else pytest.mark.slow) for p in URDFS])
def test_every_installed_urdf_runs_or_is_refused_in_one_line(urdf, capsys):
    """A 30 deg move on every joint of every installed URDF: exit 0, 2 or 3, never a traceback.

    Exit 3 (not settled) is honest for a 0.2 s run; 2 comes with one clear line.
    """
    try:
        robot = ivsrc.load_robot(urdf)
    except ivsrc.IvsrcError:
        robot = None  # refused at load: the CLI says so in one line, checked below
    target = [] if robot is None else ["--target-deg",
                                       *map(str, np.rad2deg(robot.theta_ref) + 30.0)]
    code = main(["simulate", "--robot", str(urdf), "--duration", "0.2", *target])
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if ln.startswith("ivsrc:")]
    assert code in (0, 2, 3)
    assert code == 0 or len(err) == 1
    assert len(URDFS) >= 30
