"""Control around the cell's impedance loop: the admittance law (the paper's eqs. (3)
and (4)) and the reference it follows.

Imports the cell room only.
"""

from sim.control.admittance import Admittance as Admittance
from sim.control.admittance import AdmittanceConfig as AdmittanceConfig
from sim.control.reference import Reference as Reference

__all__ = ["Admittance", "AdmittanceConfig", "Reference"]
