"""Will it jump on the real robot: perturbed worlds, the hardware loop, Monte Carlo trials and studies."""

from .hardware import HardwareLoop
from .perturbation import Perturbation, World, sample_seed
from .trial import CONTROLLERS, TrialSpec, perturbed_robot, run_trial, run_world

__all__ = [
    "CONTROLLERS",
    "HardwareLoop",
    "Perturbation",
    "TrialSpec",
    "World",
    "perturbed_robot",
    "run_trial",
    "run_world",
    "sample_seed",
]
