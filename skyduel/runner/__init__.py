"""Population training (AMSPBH, AMSPB, AMSDRL as configs of the egta PSRO loop): configs, run directory."""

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
from skyduel.runner.loop import GenerationLoop, final_win_rates
from skyduel.runner.members import Member
from skyduel.runner.oracle_config import OracleConfig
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
    "OracleConfig",
    "PretrainConfig",
    "RunConfig",
    "RunDirectory",
    "World",
    "compare_runs",
    "config_differences",
    "default_run_name",
    "final_win_rates",
    "load_run_config",
    "make_world",
    "method_preset",
    "quick_default",
    "resume_run",
    "start_run",
]
