"""Independent checks of the lumped model: the closed form (sympy), beam finite elements (OpenSeesPy) and random mechanisms for property tests."""
