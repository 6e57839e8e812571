"""A real robot for deploy: the Franka through franky (``franky-control``, libfranka)."""
