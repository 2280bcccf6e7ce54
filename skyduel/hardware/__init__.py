"""Crazyflie flights: cflib link, motion capture, state estimation, safety and the trial runner."""

__all__: list[str] = []
