"""Crazyflie flights: cflib link, motion capture, state estimation, safety and the trial runner.

See ``docs/hardware.md``. Nothing here imports cflib or motioncapture until a real link or source is used.
"""

from skyduel.hardware.cflib_link import CflibLink, rate_mode_for
from skyduel.hardware.clock import Clock, RealClock, SimulatedClock
from skyduel.hardware.estimation import DroneEstimator, EstimatorConfig, estimates_to_state
from skyduel.hardware.firmware_app import export_firmware_app
from skyduel.hardware.link import CrazyflieLink, FlightPhase, LinkError, Telemetry
from skyduel.hardware.mocap import MotionCaptureSource, PoseSample, PoseSource, SimulatedPoseSource
from skyduel.hardware.reference import simulate_engagement
from skyduel.hardware.runner import ABORTED, REFUSED, TrialConfig, TrialResult, TrialRunner, classify_outcome
from skyduel.hardware.safety import SafetyAction, SafetyConfig, SafetyEvent, SafetyMonitor
from skyduel.hardware.session import (
    MocapNoise,
    Session,
    hardware_session,
    resolve_c_policy,
    resolve_policy,
    simulated_session,
)
from skyduel.hardware.sim_crazyflie import SimulatedCrazyflie
from skyduel.hardware.sim_link import FirmwareConfig, SimulatedFleet
from skyduel.hardware.sim_onboard import OnboardAppConfig, SimulatedOnboardApp
from skyduel.hardware.summary import SUMMARY_COLUMNS, trials_summary
from skyduel.hardware.thrust import Platform, thrust_command, thrust_newton
from skyduel.hardware.trial_log import TrialLog, read_trial_log, write_trial_log

__all__ = [
    "ABORTED", "REFUSED", "SUMMARY_COLUMNS", "CflibLink", "Clock", "CrazyflieLink", "DroneEstimator",
    "EstimatorConfig", "FirmwareConfig", "FlightPhase", "LinkError", "MocapNoise", "MotionCaptureSource",
    "OnboardAppConfig", "Platform", "PoseSample", "PoseSource", "RealClock", "SafetyAction", "SafetyConfig",
    "SafetyEvent", "SafetyMonitor", "Session", "SimulatedClock", "SimulatedCrazyflie", "SimulatedFleet",
    "SimulatedOnboardApp", "SimulatedPoseSource", "Telemetry", "TrialConfig", "TrialLog", "TrialResult",
    "TrialRunner", "classify_outcome", "estimates_to_state", "export_firmware_app", "hardware_session",
    "rate_mode_for", "read_trial_log", "resolve_c_policy", "resolve_policy", "simulate_engagement",
    "simulated_session", "thrust_command", "thrust_newton", "trials_summary", "write_trial_log",
]
