"""Numerical building blocks with no knowledge of helicopters: a dense QP solver."""
