"""Numerical integration shared by the planner and the simulator (Runge–Kutta steps)."""

from .integrators import ORDER, DormandPrince, rk4_second_order_step

__all__ = ["ORDER", "DormandPrince", "rk4_second_order_step"]
