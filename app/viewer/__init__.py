"""The 3-D view (viser): the cell's scene, overlays, the haptic gizmo and the panel.

A front door like :mod:`app.api`: it reads snapshots and calls
:mod:`app.services`, never the REST routes.

* :mod:`~app.viewer.scene`: the cell's bodies, pushed at 30 Hz by their own thread.
* :mod:`~app.viewer.overlays` (+ :mod:`~app.viewer.overlay_geometry`): force arrow,
  spring line, demonstrations, the tube, the force field.
* :mod:`~app.viewer.gizmo`: one haptic gizmo per browser; :mod:`~app.viewer.control`:
  who holds control.
* :mod:`~app.viewer.panel` (+ :mod:`~app.viewer.text`): the panel;
  :mod:`~app.viewer.actions`: what its buttons do.
* :mod:`~app.viewer.view`: :class:`StudioGui`, which wires them and runs the view loop.
"""

from app.viewer.view import StudioGui

__all__ = ["StudioGui"]
