"""Physical and controller parameters of a quadrotor (SI units, rotor speeds in rad/s).

``QuadrotorParams.crazyflie_brushless()`` gives the Crazyflie 2.1 Brushless. The paper adapts its
parameters "coarsely from the Crazyflie brushed identification" (Forster 2015) and covers the rest with
the domain randomization of its Table I; each constant below cites where it comes from.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from skyduel.config import Checked, non_negative, positive

__all__ = ["GRAVITY", "QuadrotorParams"]

GRAVITY = 9.81  # m/s^2, the paper's g = [0, 0, -9.81]


@dataclasses.dataclass(frozen=True)
class QuadrotorParams(Checked):
    """Nominal parameters of one quadrotor model (X configuration, rotors 1..4 as below)."""

    mass: float = positive()
    """Total mass m [kg]."""
    inertia: tuple[float, float, float] = positive()
    """Diagonal of the inertia tensor J = diag(J_xx, J_yy, J_zz) [kg m^2]."""
    arm_length: float = positive()
    """Distance l from the centre to each motor [m]."""
    k_eta: float = positive()
    """Thrust coefficient: f_i = k_eta * Omega_i^2 [N / (rad/s)^2]."""
    k_m: float = positive()
    """Moment coefficient: tau_i = k_m * Omega_i^2 [N m / (rad/s)^2]."""
    tau_mot: float = positive()
    """Motor time constant tau_mot of the first-order rotor lag [s]."""
    omega_max: float = positive()
    """Largest rotor speed Omega_max [rad/s]."""
    k_aero_xy: float = non_negative()
    """Drag coefficient k_xy of f_aero = -(sum Omega) K_aero v_B [N / ((rad/s) (m/s))]."""
    k_aero_z: float = non_negative()
    """Drag coefficient k_z of f_aero [N / ((rad/s) (m/s))]."""
    rate_kp: tuple[float, float, float] = non_negative()
    """Body-rate PID proportional gains (roll, pitch, yaw) [1/s]: desired angular acceleration per rad/s."""
    rate_ki: tuple[float, float, float] = non_negative()
    """Body-rate PID integral gains [1/s^2]."""
    rate_kd: tuple[float, float, float] = non_negative()
    """Body-rate PID derivative gains [-]."""
    rate_integral_limit: tuple[float, float, float] = non_negative()
    """Anti-windup clamp on the integral of the rate error [rad]."""
    omega_max_xy: float = positive()
    """Roll/pitch body-rate command limit omega_max^xy of the action mapping [rad/s]."""
    omega_max_z: float = positive()
    """Yaw body-rate command limit omega_max^z of the action mapping [rad/s]."""
    thrust_max: float = positive()
    """Collective thrust command limit T_max of the action mapping [N]."""

    @property
    def hover_rotor_speed(self) -> float:
        """Rotor speed at which four rotors carry the weight [rad/s]."""
        return math.sqrt(self.mass * GRAVITY / (4.0 * self.k_eta))

    @property
    def max_total_thrust(self) -> float:
        """Largest collective thrust the rotors can make, 4 k_eta Omega_max^2 [N]."""
        return 4.0 * self.k_eta * self.omega_max**2

    @property
    def thrust_to_weight(self) -> float:
        """Largest collective thrust over weight."""
        return self.max_total_thrust / (self.mass * GRAVITY)

    @property
    def allocation(self) -> np.ndarray:
        """(3, 4) matrix M with body torques = M @ rotor thrusts, X configuration.

        Rotor order and spin follow the Crazyflie firmware (motors M1..M4 clockwise from the front right,
        viewed from above): M1 front-right (+x, -y) spins clockwise, M2 rear-right (-x, -y)
        counter-clockwise, M3 rear-left (-x, +y) clockwise, M4 front-left (+x, +y) counter-clockwise. A
        rotor spinning clockwise (seen from above) puts a counter-clockwise (+z) reaction torque on the body.
        """
        d = self.arm_length / math.sqrt(2.0)
        c = self.k_m / self.k_eta
        return np.array(
            [
                [-d, -d, d, d],  # roll torque: thrust on the +y side rolls positive
                [-d, d, d, -d],  # pitch torque: thrust on the -x side pitches nose-up (positive)
                [c, -c, c, -c],  # yaw torque: reaction of the rotor drag
            ],
            dtype=np.float64,
        )

    def replace(self, **changes: float | tuple[float, float, float]) -> QuadrotorParams:
        """Return a copy with ``changes`` applied and validated."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def crazyflie_brushless(cls) -> QuadrotorParams:
        """The Crazyflie 2.1 Brushless, from public sources cited next to each value."""
        # Bitcraze firmware src/platform/interface/platform_defaults_cf21bl.h: THRUST_MAX = 0.2 N per motor.
        thrust_max_per_motor = 0.2
        # utiasDSL/drone-models params.toml [cf21B_500]: 0.2 N per motor is reached near 2268 rad/s.
        omega_max = 2268.0
        k_eta = thrust_max_per_motor / omega_max**2  # = 3.89e-8 N/(rad/s)^2
        return cls(
            # platform_defaults_cf21bl.h CF_MASS = 0.0393 kg (guards, 350 mAh battery, Lighthouse deck).
            mass=0.0393,
            # utiasDSL/drone-models params.toml [cf21B_500]: J = diag(25e-6, 28e-6, 49e-6) kg m^2.
            inertia=(25e-6, 28e-6, 49e-6),
            # platform_defaults_cf21bl.h ARM_LENGTH = 0.050 m (motor to centre).
            arm_length=0.050,
            k_eta=k_eta,
            # platform_defaults_cf21bl.h THRUST2TORQUE = 0.00569 N m of yaw torque per N of thrust.
            k_m=0.00569 * k_eta,
            # Forster 2015 (Crazyflie 2.0 identification): rotor time constants 0.0125 s up, 0.025 s down;
            # the slower one is used, Table I randomizes it by [0.8, 1.2].
            tau_mot=0.025,
            omega_max=omega_max,
            # Forster 2015: f_aero = K (sum Omega) v_B with K = diag(-9.1785e-7, -9.1785e-7, -10.311e-7).
            k_aero_xy=9.1785e-7,
            k_aero_z=10.311e-7,
            # Rate PID in SI units: desired angular acceleration [rad/s^2] per rad/s of rate error (K_p),
            # per rad of integrated error (K_i), and per rad/s^2 of measured angular acceleration (K_d,
            # derivative on the measurement). The firmware's 200/400/2.5 (roll/pitch) are in PWM units per
            # deg/s, so only their shape is reused (K_d / K_p = 0.0125 s, as 2.5 / 200). Tuned here for the
            # nominal motor lag: a rate step overshoots ~2% and settles within 5% in ~0.11 s (roll/pitch)
            # and ~0.16 s (yaw), and stays < 10% / < 0.22 s at the Table I extremes (tests/dynamics).
            rate_kp=(25.0, 25.0, 15.0),
            rate_ki=(5.0, 5.0, 3.0),
            rate_kd=(0.3, 0.3, 0.15),
            rate_integral_limit=(1.0, 1.0, 1.0),
            # Command limits of the action mapping: the paper's hardware flights reach 6.08 rad/s; the
            # firmware's rate mode caps roll/pitch rates at 720 deg/s. 10 rad/s roll/pitch and 3 rad/s yaw
            # leave headroom without exceeding what the PID can track.
            omega_max_xy=10.0,
            omega_max_z=3.0,
            # T_max = 4 k_eta Omega_max^2 = 0.8 N, thrust-to-weight 2.07 as on the real vehicle.
            thrust_max=4.0 * thrust_max_per_motor,
        )
