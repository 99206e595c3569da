"""Bad input at the door: one line naming what is wrong, exit 2, nothing written.

Each case runs the command line in process, in an empty working folder that
holds a few prepared inputs (a file in the way, damaged run directories), and
checks that the command refused it the way every command must: status 2, one
line on stderr naming the key, option or file, no traceback, and the folder's
tree unchanged (no half-written run directory).
"""

from __future__ import annotations

import os
import pickle
import shutil
from pathlib import Path

import pytest

from evorob.cli.main import main

SMOKE = ["-p", "smoke", "--no-progress"]
DEMO = ["evolve", "demo", *SMOKE]
GAIT = ["gait", "evolve", *SMOKE]
SOCCER = ["soccer", "evolve", *SMOKE]
STUDY = ["soccer", "experiment", *SMOKE, "--seeds", "1"]
ABLATE = ["soccer", "ablate", *SMOKE, "--seeds", "1", "--dir", "{tmp}/abl"]
VISION = ["vision", "evolve", *SMOKE]
EVAL = ["vision", "evaluate", "seed", "--data", "{tmp}"]
DRIVE = ["vision", "drive", "-p", "smoke", "--out", "{tmp}/drives"]
COMPARE = ["vision", "compare", "-p", "smoke", "--out", "{tmp}/cmp"]
COLLECT = ["vision", "collect", "-p", "smoke", "--out", "{tmp}/frames"]
LIVE = ["vision", "live", "-p", "smoke", "--frames", "{tmp}", "--no-display"]
ROOT = hasattr(os, "geteuid") and os.geteuid() == 0

# (command line, what its one line must name); {tmp} is the working folder,
# {file} a file in it, the other names prepared inputs (see _workspace).
CASES = [
    # the engine demo: shared options
    pytest.param([*DEMO, "--seed", "-1"], "--seed", id="demo-seed-negative"),
    pytest.param([*DEMO, "--checkpoint-every", "0"], "--checkpoint-every", id="demo-ckpt-0"),
    pytest.param([*DEMO, "--checkpoint-every", "-3"], "--checkpoint-every", id="demo-ckpt-neg"),
    pytest.param([*DEMO, "--workers", "0"], "--workers", id="demo-workers-0"),
    pytest.param([*DEMO, "--workers", "-1"], "--workers", id="demo-workers-neg"),
    pytest.param([*DEMO, "--wall-time", "-5"], "--wall-time", id="demo-wall-neg"),
    pytest.param([*DEMO, "--wall-time", "nan"], "--wall-time", id="demo-wall-nan"),
    pytest.param([*DEMO, "--wall-time", "inf"], "--wall-time", id="demo-wall-inf"),
    pytest.param([*DEMO, "--wall-time", "0"], "--wall-time", id="demo-wall-0"),
    pytest.param([*DEMO, "--local-cluster", "-1"], "--local-cluster", id="demo-local-cluster-neg"),
    pytest.param([*DEMO, "--local-cluster", "0"], "--local-cluster", id="demo-local-cluster-0"),
    pytest.param([*DEMO, "--cluster", "tcp://host"], "--cluster", id="demo-cluster-no-port"),
    pytest.param(
        [*DEMO, "--cluster-timeout", "-1"], "--cluster-timeout", id="demo-cluster-timeout"
    ),
    pytest.param([*DEMO, "--out", "{file}"], "--out", id="demo-out-file"),
    pytest.param([*DEMO, "--out", "{file}/sub"], "--out", id="demo-out-under-file"),
    pytest.param([*DEMO, "--out", "/sys"], "/sys", id="demo-out-sys"),
    pytest.param([*DEMO, "--out", "/proc/evorob"], "/proc", id="demo-out-proc"),
    pytest.param(
        [*DEMO, "--out", "{rodir}"],
        "--out",
        id="demo-out-read-only",
        marks=pytest.mark.skipif(ROOT, reason="root writes into read-only folders"),
    ),
    # the engine demo: config ranges
    pytest.param([*DEMO, "--set", "elitism=100"], "elitism", id="demo-elitism-ge-pop"),
    pytest.param([*DEMO, "--set", "elitism=-1"], "elitism", id="demo-elitism-neg"),
    pytest.param(
        [*DEMO, "--set", "selection.tournament_size=0"],
        "selection.tournament_size",
        id="demo-tournament-0",
    ),
    pytest.param(
        [*DEMO, "--set", "selection.truncation_fraction=0"],
        "selection.truncation_fraction",
        id="demo-truncation-0",
    ),
    pytest.param(
        [*DEMO, "--set", "selection.truncation_fraction=1.5"],
        "selection.truncation_fraction",
        id="demo-truncation-big",
    ),
    pytest.param(
        [*DEMO, "--set", "selection.scheme=best"], "selection.scheme", id="demo-scheme-unknown"
    ),
    pytest.param([*DEMO, "--set", "generations=0"], "generations", id="demo-generations-0"),
    pytest.param([*DEMO, "--set", "generations=-1"], "generations", id="demo-generations-neg"),
    pytest.param([*DEMO, "--set", "sigma=nan"], "sigma", id="demo-sigma-nan"),
    pytest.param([*DEMO, "--set", "sigma=inf"], "sigma", id="demo-sigma-inf"),
    pytest.param([*DEMO, "--set", "sigma=-1"], "sigma", id="demo-sigma-neg"),
    pytest.param([*DEMO, "--set", "p_mutation=2"], "p_mutation", id="demo-p-mutation-2"),
    pytest.param([*DEMO, "--set", "p_crossover=-0.1"], "p_crossover", id="demo-p-crossover"),
    pytest.param([*DEMO, "--set", "population_size=1"], "population_size", id="demo-pop-1"),
    pytest.param([*DEMO, "--set", "dimensions=0"], "dimensions", id="demo-dimensions-0"),
    pytest.param([*DEMO, "--set", "delay=-1"], "delay", id="demo-delay-neg"),
    pytest.param([*DEMO, "--set", "generations=ten"], "generations", id="demo-generations-str"),
    pytest.param([*DEMO, "--set", "nosuchkey=1"], "nosuchkey", id="demo-unknown-key"),
    pytest.param([*DEMO, "--set", "elitism"], "elitism", id="demo-set-no-value"),
    pytest.param(["evolve", "demo", "-p", "nosuch"], "nosuch", id="demo-unknown-preset"),
    pytest.param([*DEMO, "--config", "{tmp}/missing.toml"], "missing.toml", id="demo-no-config"),
    pytest.param([*DEMO, "--config", "{badtoml}"], "bad.toml", id="demo-config-out-of-range"),
    # sweeps, resume, report and the all-systems demo
    pytest.param(
        ["sweep", "demo", *SMOKE, "--seeds", "1", "--dir", "{file}"], "--dir", id="sweep-dir-file"
    ),
    pytest.param(
        ["sweep", "demo", *SMOKE, "--seeds", "1", "--out", "/sys"], "/sys", id="sweep-out-sys"
    ),
    pytest.param(
        ["sweep", "demo", *SMOKE, "--seeds", "1", "--workers", "0"],
        "--workers",
        id="sweep-workers-0",
    ),
    pytest.param(
        ["sweep", "demo", *SMOKE, "--seeds", "1", "--set", "elitism=100"],
        "elitism",
        id="sweep-elitism",
    ),
    pytest.param(["sweep", "demo", *SMOKE, "--seeds", "0"], "--seeds", id="sweep-seeds-0"),
    pytest.param(["resume", "{badshape}", "--no-progress"], "checkpoint", id="resume-wrong-shape"),
    pytest.param(["resume", "{badsize}", "--no-progress"], "checkpoint", id="resume-wrong-size"),
    pytest.param(["resume", "{badstate}", "--no-progress"], "checkpoint", id="resume-not-a-state"),
    pytest.param(["resume", "{goodrun}", "--workers", "0"], "--workers", id="resume-workers-0"),
    pytest.param(["resume", "{tmp}/nowhere"], "nowhere", id="resume-no-run"),
    pytest.param(
        ["report", "{cutsweep}", "--out", "{tmp}/rep"], "sweep.json", id="report-cut-sweep"
    ),
    pytest.param(
        ["report", "{cutsummary}", "--out", "{tmp}/rep"], "summary.json", id="report-cut-summary"
    ),
    pytest.param(
        ["report", "{cutrunjson}", "--out", "{tmp}/rep"], "run.json", id="report-cut-run-json"
    ),
    pytest.param(["report", "{goodrun}", "--out", "{file}"], "--out", id="report-out-file"),
    pytest.param(["report", "{tmp}/nowhere", "--out", "{tmp}/rep"], "nowhere", id="report-nowhere"),
    pytest.param(
        ["demo", "--scale", "smoke", "--workers", "0"], "--workers", id="all-demo-workers-0"
    ),
    pytest.param(["demo", "--scale", "huge"], "--scale", id="all-demo-scale"),
    pytest.param(["demo", "--scale", "smoke", "--out", "{file}"], "--out", id="all-demo-out-file"),
    # gait
    pytest.param([*GAIT, "--seed", "-1"], "--seed", id="gait-seed-negative"),
    pytest.param([*GAIT, "--workers", "0"], "--workers", id="gait-workers-0"),
    pytest.param([*GAIT, "--checkpoint-every", "0"], "--checkpoint-every", id="gait-ckpt-0"),
    pytest.param([*GAIT, "--wall-time", "-5"], "--wall-time", id="gait-wall-neg"),
    pytest.param([*GAIT, "--wall-time", "nan"], "--wall-time", id="gait-wall-nan"),
    pytest.param([*GAIT, "--out", "{file}"], "--out", id="gait-out-file"),
    pytest.param([*GAIT, "--out", "/sys"], "/sys", id="gait-out-sys"),
    pytest.param([*GAIT, "--set", "gaits.populations=0"], "gaits.populations", id="gait-pops-0"),
    pytest.param([*GAIT, "--set", "gaits.populations=-2"], "gaits.populations", id="gait-pops-neg"),
    pytest.param([*GAIT, "--set", "gaits.generations=-1"], "gaits.generations", id="gait-gens-neg"),
    pytest.param([*GAIT, "--set", "gaits.population=0"], "gaits.population", id="gait-pop-0"),
    pytest.param([*GAIT, "--set", "legs.population=1"], "legs.population", id="gait-legs-pop-1"),
    pytest.param([*GAIT, "--set", "legs.generations=0"], "legs.generations", id="gait-legs-gens-0"),
    pytest.param([*GAIT, "--set", "legs.elitism=16"], "legs.elitism", id="gait-legs-elitism"),
    pytest.param([*GAIT, "--set", "gaits.elitism=-1"], "gaits.elitism", id="gait-elitism-neg"),
    pytest.param([*GAIT, "--set", "sweep.low=40"], "sweep.low", id="gait-sweep-misses-length"),
    pytest.param(
        [*GAIT, "--set", "sweep.generations=0"], "sweep.generations", id="gait-sweep-gens"
    ),
    pytest.param([*GAIT, "--set", "workers=0"], "workers", id="gait-config-workers-0"),
    pytest.param([*GAIT, "--set", "physics_pulses=0"], "physics_pulses", id="gait-pulses-0"),
    pytest.param([*GAIT, "--set", "robot.spread=nan"], "robot.spread", id="gait-spread-nan"),
    pytest.param(["evolve", "gait", *SMOKE, "--seed", "-1"], "--seed", id="evolve-gait-seed"),
    pytest.param(
        ["evolve", "gait", *SMOKE, "--set", "gaits.generations=-1"],
        "gaits.generations",
        id="evolve-gait-gens-neg",
    ),
    # soccer
    pytest.param([*SOCCER, "--seed", "-1"], "--seed", id="soccer-seed-negative"),
    pytest.param([*SOCCER, "--workers", "0"], "--workers", id="soccer-workers-0"),
    pytest.param([*SOCCER, "--out", "{file}"], "--out", id="soccer-out-file"),
    pytest.param([*SOCCER, "--out", "/proc/evorob"], "/proc", id="soccer-out-proc"),
    pytest.param(
        [*SOCCER, "--set", "evolution.elitism=100"], "evolution.elitism", id="soccer-elitism"
    ),
    pytest.param(
        [*SOCCER, "--set", "evolution.population=1"], "evolution", id="soccer-population-1"
    ),
    pytest.param([*SOCCER, "--condition", "nosuch"], "--condition", id="soccer-condition"),
    pytest.param(["soccer", "experiment", *SMOKE, "--seeds", "0"], "--seeds", id="soccer-seeds-0"),
    pytest.param(
        ["soccer", "experiment", *SMOKE, "--seeds", "1", "--dir", "{file}"],
        "--dir",
        id="soccer-study-dir-file",
    ),
    pytest.param(
        ["soccer", "ablate", *SMOKE, "--dir", "{file}"], "--dir", id="soccer-ablate-dir-file"
    ),
    pytest.param(
        ["soccer", "baselines", "-p", "smoke", "--stem", "{file}/x"], "--stem", id="soccer-stem"
    ),
    pytest.param(["evolve", "soccer", *SMOKE, "--seed", "-1"], "--seed", id="evolve-soccer-seed"),
    pytest.param([*SOCCER, "--local-cluster", "0"], "--local-cluster", id="soccer-local-cluster-0"),
    pytest.param(
        [*SOCCER, "--cluster", "not an address"], "--cluster", id="soccer-cluster-malformed"
    ),
    pytest.param(
        [*SOCCER, "--cluster-timeout", "0"], "--cluster-timeout", id="soccer-cluster-timeout-0"
    ),
    pytest.param(
        [*SOCCER, "--set", "evolution.tournament=9"],
        "evolution.tournament",
        id="soccer-tournament-gt-pop",
    ),
    pytest.param(
        [*SOCCER, "--set", "evolution.generations=0"], "evolution.generations", id="soccer-gens-0"
    ),
    pytest.param(
        [*SOCCER, "--set", "evolution.elitism=-1"], "evolution.elitism", id="soccer-elitism-neg"
    ),
    pytest.param([*SOCCER, "--set", "trial.trials=0"], "trial.trials", id="soccer-trials-0"),
    pytest.param([*SOCCER, "--set", "trial.steps=-5"], "trial.steps", id="soccer-steps-neg"),
    pytest.param([*SOCCER, "--set", "trial.dt=nan"], "trial.dt", id="soccer-dt-nan"),
    pytest.param([*SOCCER, "--set", "trial.dt=0"], "trial.dt", id="soccer-dt-0"),
    pytest.param(
        [*SOCCER, "--set", "trial.robot_region=[1, 0, 0, 1]"],
        "trial.robot_region",
        id="soccer-region",
    ),
    pytest.param(
        [*SOCCER, "--set", "trial.ball_region=[0, 1]"],
        "trial.ball_region",
        id="soccer-region-short",
    ),
    pytest.param(
        [*SOCCER, "--set", "field.goal_width=5"], "field.goal_width", id="soccer-goal-wider"
    ),
    pytest.param([*SOCCER, "--set", "field.length=-8"], "field.length", id="soccer-length-neg"),
    pytest.param(
        [*SOCCER, "--set", "field.wall_restitution=2"],
        "field.wall_restitution",
        id="soccer-restitution",
    ),
    pytest.param(
        [*SOCCER, "--set", "robot.motor_time_constant=0"],
        "robot.motor_time_constant",
        id="soccer-motor-tau-0",
    ),
    pytest.param(
        [*SOCCER, "--set", "robot.kick_half_angle_deg=200"],
        "robot.kick_half_angle_deg",
        id="soccer-kick-angle",
    ),
    pytest.param([*SOCCER, "--set", "robot.mass=inf"], "robot.mass", id="soccer-mass-inf"),
    pytest.param([*SOCCER, "--set", "ball.radius=0"], "ball.radius", id="soccer-ball-radius-0"),
    pytest.param(
        [*SOCCER, "--set", "camera.forward_hfov_deg=200"],
        "camera.forward_hfov_deg",
        id="soccer-fov",
    ),
    pytest.param(
        [*SOCCER, "--set", "camera.forward_noise=-0.1"],
        "camera.forward_noise",
        id="soccer-noise-neg",
    ),
    pytest.param(
        [*SOCCER, "--set", "camera.omni_radius_px=0"],
        "camera.omni_radius_px",
        id="soccer-omni-px-0",
    ),
    pytest.param(
        [*SOCCER, "--set", "modules.basic_p=1.5"], "modules.basic_p", id="soccer-sustain-p"
    ),
    pytest.param(
        [*SOCCER, "--set", "modules.max_steps=0"], "modules.max_steps", id="soccer-max-steps-0"
    ),
    pytest.param(
        [*SOCCER, "--set", "modules.offensive_b=2"], "modules.offensive_b", id="soccer-offensive-b"
    ),
    pytest.param([*SOCCER, "--set", "genome.centres=0"], "genome.centres", id="soccer-centres-0"),
    pytest.param(
        [*SOCCER, "--set", "genome.diagonal_range=[3, 1]"],
        "genome.diagonal_range",
        id="soccer-diag-range",
    ),
    pytest.param(
        [*SOCCER, "--set", "genome.crossover_rate=inf"],
        "genome.crossover_rate",
        id="soccer-crossover-inf",
    ),
    pytest.param(
        [*SOCCER, "--set", "fitness.weights=[0, 0, 0, 0]"],
        "fitness.weights",
        id="soccer-weights-zero",
    ),
    pytest.param(
        [*SOCCER, "--set", "fitness.weights=[-1, 1, 1, 1]"],
        "fitness.weights[0]",
        id="soccer-weight-neg",
    ),
    pytest.param(
        [*SOCCER, "--set", "fitness.kick_cap=0"], "fitness.kick_cap", id="soccer-kick-cap-0"
    ),
    pytest.param(
        [*SOCCER, "--set", "keeper.radius=0"], "keeper.radius", id="soccer-keeper-radius-0"
    ),
    pytest.param(
        [*SOCCER, "--set", "showcase.trials=0"], "showcase.trials", id="soccer-showcase-trials-0"
    ),
    pytest.param(
        [*SOCCER, "--set", "showcase.seed=-1"], "showcase.seed", id="soccer-showcase-seed"
    ),
    pytest.param([*SOCCER, "--set", "threads=-1"], "threads", id="soccer-threads-neg"),
    pytest.param([*SOCCER, "--set", "condition='all'"], "condition", id="soccer-set-condition"),
    pytest.param([*SOCCER, "--set", "robot.wings=2"], "robot.wings", id="soccer-unknown-key"),
    pytest.param([*SOCCER, "--set", "trial.trials=many"], "trial.trials", id="soccer-trials-str"),
    pytest.param([*STUDY, "--test-trials", "0"], "--test-trials", id="soccer-study-test-trials-0"),
    pytest.param([*STUDY, "--workers", "0"], "--workers", id="soccer-study-workers-0"),
    pytest.param(
        [*STUDY, "--local-cluster", "0"], "--local-cluster", id="soccer-study-local-cluster-0"
    ),
    pytest.param(
        [*STUDY, "--cluster", "tcp://host:70000"], "--cluster", id="soccer-study-cluster-port"
    ),
    pytest.param([*STUDY, "--out", "/sys"], "/sys", id="soccer-study-out-sys"),
    pytest.param([*STUDY, "--set", "trial.trials=0"], "trial.trials", id="soccer-study-trials-0"),
    pytest.param([*ABLATE, "--seeds", "0"], "--seeds", id="soccer-ablate-seeds-0"),
    pytest.param([*ABLATE, "--generations", "0"], "--generations", id="soccer-ablate-gens-0"),
    pytest.param(
        [*ABLATE, "--test-trials", "0"], "--test-trials", id="soccer-ablate-test-trials-0"
    ),
    pytest.param([*ABLATE, "--workers", "-1"], "--workers", id="soccer-ablate-workers-neg"),
    pytest.param([*ABLATE, "--cell", "nope"], "--cell", id="soccer-ablate-cell"),
    pytest.param([*ABLATE, "--condition", "all"], "--condition", id="soccer-ablate-condition"),
    pytest.param(
        ["soccer", "baselines", "-p", "smoke", "--trials", "0"],
        "--trials",
        id="soccer-baselines-trials-0",
    ),
    pytest.param(
        ["soccer", "baselines", "-p", "smoke", "--seed", "-1"], "--seed", id="soccer-baselines-seed"
    ),
    pytest.param(
        ["soccer", "baselines", "-p", "smoke", "--stem", "/sys/x"],
        "--stem",
        id="soccer-baselines-stem-sys",
    ),
    pytest.param(
        ["soccer", "summarise", "{tmp}/nowhere"], "nowhere", id="soccer-summarise-nowhere"
    ),
    pytest.param(
        ["soccer", "summarise", "{tmp}", "--test-trials", "0"],
        "--test-trials",
        id="soccer-summarise-trials-0",
    ),
    pytest.param(["soccer", "replay", "{tmp}/nowhere"], "nowhere", id="soccer-replay-nowhere"),
    pytest.param(
        ["soccer", "replay", "{goodrun}", "--trials", "0"], "--trials", id="soccer-replay-trials-0"
    ),
    pytest.param(
        ["soccer", "replay", "{goodrun}", "--seed", "-1"], "--seed", id="soccer-replay-seed"
    ),
    pytest.param(
        ["soccer", "replay", "{goodrun}"], "not a soccer run", id="soccer-replay-not-soccer"
    ),
    # vision
    pytest.param([*VISION, "--seed", "-1"], "--seed", id="vision-seed-negative"),
    pytest.param([*VISION, "--workers", "0"], "--workers", id="vision-workers-0"),
    pytest.param([*VISION, "--wall-time", "nan"], "--wall-time", id="vision-wall-nan"),
    pytest.param([*VISION, "--out", "{file}"], "--out", id="vision-out-file"),
    pytest.param([*VISION, "--columns", "0"], "data.columns", id="vision-columns-0"),
    pytest.param([*VISION, "--test-fraction", "1.5"], "data.test_fraction", id="vision-fraction"),
    pytest.param([*VISION, "--set", "gp.population=1"], "gp.population", id="vision-pop-1"),
    pytest.param([*VISION, "--set", "gp.crossover=2"], "gp.crossover", id="vision-crossover"),
    pytest.param([*VISION, "--set", "gp.tournament=0"], "gp.tournament", id="vision-tournament"),
    pytest.param([*VISION, "--set", "gp.elitism=12"], "gp.elitism", id="vision-elitism"),
    pytest.param([*VISION, "--set", "gp.generations=0"], "gp.generations", id="vision-gens-0"),
    pytest.param([*VISION, "--resize", "1x1"], "--resize", id="vision-resize"),
    pytest.param(["evolve", "vision", *SMOKE, "--seed", "-1"], "--seed", id="evolve-vision-seed"),
    # found bad only once the run has started: its directory is removed again
    pytest.param([*VISION, "--data", "{tmp}/nowhere"], "nowhere", id="vision-data-missing"),
    pytest.param([*VISION, "--validate", "{tmp}/nowhere"], "nowhere", id="vision-validate-missing"),
    pytest.param(
        ["evolve", "vision", *SMOKE, "--set", 'data.folders=["{tmp}/nowhere"]'],
        "nowhere",
        id="evolve-vision-folder-missing",
    ),
    pytest.param(
        [*GAIT, "--set", "robot.calibration_file=nofile.csv"],
        "nofile.csv",
        id="gait-no-calibration",
    ),
    pytest.param(
        ["evolve", "gait", *SMOKE, "--set", "robot.calibration_file=nofile.csv"],
        "nofile.csv",
        id="evolve-gait-no-calibration",
    ),
    pytest.param(
        ["evolve", "vision", *SMOKE, "--set", "gp.max_nodes=0"],
        "gp.max_nodes",
        id="evolve-vision-nodes",
    ),
    pytest.param([*EVAL, "--columns", "0"], "--columns", id="evaluate-columns-0"),
    pytest.param([*EVAL, "--chunk", "0"], "--chunk", id="evaluate-chunk-0"),
    pytest.param([*EVAL, "--json", "{file}/x.json"], "--json", id="evaluate-json-under-file"),
    pytest.param([*EVAL, "--json", "{tmp}"], "--json", id="evaluate-json-is-folder"),
    pytest.param([*EVAL, "--figure", "{file}/x.png"], "--figure", id="evaluate-figure-under-file"),
    pytest.param([*EVAL, "--figure", "/sys/x.png"], "--figure", id="evaluate-figure-sys"),
    pytest.param(
        ["vision", "scenes", "-p", "smoke", "--n", "2", "--out", "{file}/x"],
        "--out",
        id="scenes-out-under-file",
    ),
    pytest.param(
        ["vision", "scenes", "-p", "smoke", "--out", "{tmp}/s", "--seed", "-1"],
        "--seed",
        id="scenes-seed-negative",
    ),
    pytest.param(
        ["vision", "scenes", "-p", "smoke", "--out", "{tmp}/s", "--n", "0"], "--n", id="scenes-n-0"
    ),
    pytest.param(["vision", "cv", "--data", "{tmp}", "--folds", "1"], "--folds", id="cv-folds-1"),
    pytest.param(["vision", "cv", "--data", "{tmp}", "--seed", "-1"], "--seed", id="cv-seed"),
    pytest.param(["vision", "cv", "--data", "{tmp}", "--out", "{file}"], "--out", id="cv-out-file"),
    pytest.param(
        ["vision", "cv", "--data", "{tmp}", "--train-columns", "0"],
        "--train-columns",
        id="cv-train-columns-0",
    ),
    pytest.param(
        ["vision", "cv", "--data", "{tmp}", "--inner-validate", "1"],
        "--inner-validate",
        id="cv-inner-validate-1",
    ),
    # driving: vision drive, compare and live
    pytest.param([*DRIVE, "--world", "-1"], "--world", id="drive-world-negative"),
    pytest.param([*DRIVE, "--seed", "-1"], "--seed", id="drive-seed-negative"),
    pytest.param([*DRIVE, "--minutes", "0"], "--minutes", id="drive-minutes-0"),
    pytest.param([*DRIVE, "--minutes", "nan"], "--minutes", id="drive-minutes-nan"),
    pytest.param([*DRIVE, "--minutes", "inf"], "--minutes", id="drive-minutes-inf"),
    pytest.param([*DRIVE, "--video-every", "0"], "--video-every", id="drive-video-every-0"),
    pytest.param([*DRIVE, "--video", "avi"], "--video", id="drive-video-kind"),
    pytest.param([*DRIVE, "--controller", "autopilot"], "--controller", id="drive-controller"),
    pytest.param([*DRIVE, "--base", "hover"], "--base", id="drive-base"),
    pytest.param([*DRIVE, "--program", "nosuchprogram"], "nosuchprogram", id="drive-program"),
    pytest.param(
        ["vision", "drive", "-p", "smoke", "--out", "{file}"], "--out", id="drive-out-file"
    ),
    pytest.param(["vision", "drive", "-p", "smoke", "--out", "/sys/x"], "/sys", id="drive-out-sys"),
    pytest.param([*DRIVE, "--set", "minutes=-1"], "minutes", id="drive-set-minutes"),
    pytest.param([*COMPARE, "--worlds", "0"], "--worlds", id="compare-worlds-0"),
    pytest.param([*COMPARE, "--seeds", "0"], "--seeds", id="compare-seeds-0"),
    pytest.param([*COMPARE, "--workers", "0"], "--workers", id="compare-workers-0"),
    pytest.param([*COMPARE, "--first-world", "-1"], "--first-world", id="compare-first-world"),
    pytest.param([*COMPARE, "--seed", "-1"], "--seed", id="compare-seed-negative"),
    pytest.param([*COMPARE, "--tune-seed", "-1"], "--tune-seed", id="compare-tune-seed"),
    pytest.param([*COMPARE, "--minutes", "-2"], "--minutes", id="compare-minutes-neg"),
    pytest.param([*COMPARE, "--controller", "autopilot"], "--controller", id="compare-controller"),
    pytest.param([*COMPARE, "--base", "hover"], "--base", id="compare-base"),
    pytest.param([*COMPARE, "--program", "nosuchprogram"], "nosuchprogram", id="compare-program"),
    pytest.param(
        ["vision", "compare", "-p", "smoke", "--out", "{file}/x"],
        "--out",
        id="compare-out-under-file",
    ),
    pytest.param([*COLLECT, "--worlds", "0"], "--worlds", id="collect-worlds-0"),
    pytest.param([*COLLECT, "--per-world", "0"], "--per-world", id="collect-per-world-0"),
    pytest.param([*COLLECT, "--first-world", "-1"], "--first-world", id="collect-first-world"),
    pytest.param([*COLLECT, "--seed", "-1"], "--seed", id="collect-seed-negative"),
    pytest.param([*COLLECT, "--minutes", "0"], "--minutes", id="collect-minutes-0"),
    pytest.param([*COLLECT, "--controller", "autopilot"], "--controller", id="collect-controller"),
    pytest.param([*COLLECT, "--base", "hover"], "--base", id="collect-base"),
    pytest.param([*COLLECT, "--program", "nosuchprogram"], "nosuchprogram", id="collect-program"),
    pytest.param(
        ["vision", "collect", "-p", "smoke", "--out", "{file}/x"],
        "--out",
        id="collect-out-under-file",
    ),
    pytest.param(
        ["vision", "collect", "-p", "smoke", "--out", "{tmp}"], "not empty", id="collect-out-full"
    ),
    pytest.param(
        ["vision", "live", "-p", "smoke", "--no-display"], "--camera", id="live-no-source"
    ),
    pytest.param([*LIVE, "--camera", "0"], "--camera", id="live-two-sources"),
    pytest.param(
        ["vision", "live", "-p", "smoke", "--camera", "-1"], "--camera", id="live-camera-negative"
    ),
    pytest.param(
        ["vision", "live", "-p", "smoke", "--frames", "{tmp}/nowhere"],
        "nowhere",
        id="live-frames-missing",
    ),
    pytest.param([*LIVE, "--fps", "-1"], "--fps", id="live-fps-neg"),
    pytest.param([*LIVE, "--fps", "nan"], "--fps", id="live-fps-nan"),
    pytest.param([*LIVE, "--max-frames", "0"], "--max-frames", id="live-max-frames-0"),
    pytest.param([*LIVE, "--watchdog", "-0.5"], "--watchdog", id="live-watchdog-neg"),
    pytest.param([*LIVE, "--udp", "host:99999"], "--udp", id="live-udp-port"),
    pytest.param([*LIVE, "--udp", "host:port"], "--udp", id="live-udp-malformed"),
    pytest.param([*LIVE, "--serial", "{tmp}"], "--serial", id="live-serial-folder"),
    pytest.param([*LIVE, "--serial", "{file}/tty"], "--serial", id="live-serial-under-file"),
    pytest.param([*LIVE, "--controller", "autopilot"], "--controller", id="live-controller"),
    pytest.param([*LIVE, "--program", "truth"], "truth", id="live-program-truth"),
]


def _call(args: list[str]) -> int:
    try:
        main(args)
    except SystemExit as exc:
        return 0 if exc.code is None else exc.code
    return 0


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory) -> Path:
    """A finished smoke run of the demo (made once; each case copies it)."""
    root = tmp_path_factory.mktemp("demo-run")
    assert _call([*DEMO, "--out", str(root)]) == 0
    [run] = (root / "demo").iterdir()
    return run


def _with_state(src: Path, dst: Path, change) -> Path:
    shutil.copytree(src, dst)
    path = dst / "checkpoint" / "state.pkl"
    state = pickle.loads(path.read_bytes())
    path.write_bytes(pickle.dumps(change(state)))
    return dst


def _mid_run(state: dict, **items) -> dict:
    # An earlier generation, so that resume loads the checkpoint and continues.
    return {**state, "generation": 3, **items}


def _workspace(tmp: Path, demo_run: Path) -> dict[str, str]:
    """The prepared inputs the cases name, all inside ``tmp``."""
    (tmp / "afile").write_text("in the way\n")
    (tmp / "bad.toml").write_text("generations = 0\n")
    rodir = tmp / "rodir"
    rodir.mkdir()
    rodir.chmod(0o555)
    good = shutil.copytree(demo_run, tmp / "goodrun")
    badshape = _with_state(
        demo_run, tmp / "badshape", lambda s: _mid_run(s, population=s["population"][:, :5])
    )
    badsize = _with_state(
        demo_run, tmp / "badsize", lambda s: _mid_run(s, population=s["population"][:7])
    )
    badstate = _with_state(demo_run, tmp / "badstate", lambda s: [1, 2, 3])
    cutsweep = tmp / "cutsweep"
    cutsweep.mkdir()
    (cutsweep / "sweep.json").write_text('{"system": "de')
    cutsummary = shutil.copytree(demo_run, tmp / "cutsummary")
    text = (cutsummary / "summary.json").read_text()
    (cutsummary / "summary.json").write_text(text[: len(text) // 2])
    cutrunjson = shutil.copytree(demo_run, tmp / "cutrunjson")
    (cutrunjson / "run.json").write_text('{"system": ')
    names = {
        "tmp": tmp,
        "file": tmp / "afile",
        "badtoml": tmp / "bad.toml",
        "rodir": rodir,
        "goodrun": good,
        "badshape": badshape,
        "badsize": badsize,
        "badstate": badstate,
        "cutsweep": cutsweep,
        "cutsummary": cutsummary,
        "cutrunjson": cutrunjson,
    }
    return {k: str(v) for k, v in names.items()}


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.mark.parametrize(("args", "names"), CASES)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(
    args, names, tmp_path, monkeypatch, capsys, demo_run
):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)  # default output folders (runs/, report/) land here
    inputs = _workspace(work, demo_run)
    argv = [a.format(**inputs) for a in args]
    before = _tree(work)
    capsys.readouterr()
    try:
        code = _call(argv)
    finally:
        (work / "rodir").chmod(0o755)
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert "Traceback" not in err
    assert names.format(**inputs) in lines[0]
    assert _tree(work) == before


def test_only_an_unstarted_run_of_this_process_is_discarded(tmp_path):
    from evorob.cli.common import discard_unstarted_run
    from evorob.errors import ConfigError

    base = tmp_path / "runs" / "demo"
    (base / "old-seed3").mkdir(parents=True)
    with pytest.raises(ConfigError, match="late"), discard_unstarted_run(base, 3):
        resumable = base / "a-seed3" / "checkpoint"
        resumable.mkdir(parents=True)
        (resumable / "state.pkl").write_bytes(b"state")
        other = base / "b-seed3"
        other.mkdir()
        (other / ".lock").write_text("pid 1 on another-host\n")
        (base / "c-seed4").mkdir()
        (base / "d-seed3").mkdir()
        raise ConfigError("late")
    assert sorted(p.name for p in base.iterdir()) == ["a-seed3", "b-seed3", "c-seed4", "old-seed3"]
    fresh = tmp_path / "new" / "runs" / "demo"
    with pytest.raises(ConfigError), discard_unstarted_run(fresh, 0):
        (fresh / "x-seed0" / "checkpoint").mkdir(parents=True)
        raise ConfigError("late")
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize(
    "args",
    [
        pytest.param(DEMO, id="demo"),
        pytest.param(GAIT, id="gait"),
        pytest.param(SOCCER, id="soccer"),
        pytest.param(["evolve", "soccer", *SMOKE], id="evolve-soccer"),
    ],
)
def test_a_full_disk_is_one_line_exit_2_and_leaves_nothing(args, tmp_path, monkeypatch, capsys):
    """ENOSPC where a full disk shows it (the fsync of a file): one line naming the file."""
    import errno

    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    capsys.readouterr()
    code = _call([*args, "--out", str(work / "runs")])
    monkeypatch.undo()
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"error: {work / 'runs'}")  # the file it could not write
    assert "No space left on device" in lines[0]
    assert _tree(work) == set()
