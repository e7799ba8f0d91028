"""Two-way SPH-FEM coupling through boundary particles that ride on the FEM surface."""
