"""The embedded simulator: generated and real-floor-plan buildings rendered with MuJoCo.

Only this package imports mujoco (see `render_gl` for how the GL backend is chosen).
"""
