"""Population training (AMSPBH, AMSPB, AMSDRL as configs of one runner): config, run directory, loop."""

from skyduel.runner.api import default_run_name, resume_run, start_run
from skyduel.runner.config import (
    METHOD_PRESETS,
    EvaluationConfig,
    MethodConfig,
    OpponentMode,
    PretrainConfig,
    RunConfig,
    load_run_config,
    method_preset,
    quick_default,
)
from skyduel.runner.cross_method import CompareResult, compare_runs
from skyduel.runner.loop import GenerationLoop
from skyduel.runner.members import Member
from skyduel.runner.rundir import RunDirectory, config_differences
from skyduel.runner.world import World, make_world

__all__ = [
    "METHOD_PRESETS",
    "CompareResult",
    "EvaluationConfig",
    "GenerationLoop",
    "Member",
    "MethodConfig",
    "OpponentMode",
    "PretrainConfig",
    "RunConfig",
    "RunDirectory",
    "World",
    "compare_runs",
    "config_differences",
    "default_run_name",
    "load_run_config",
    "make_world",
    "method_preset",
    "quick_default",
    "resume_run",
    "start_run",
]
