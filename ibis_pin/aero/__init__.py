"""Aerodynamics of the flapping bird: section polar, blade-element wings, body drag."""

from ibis_pin.aero.blade_element import AeroLoads, BladeElementModel, StripLayout
from ibis_pin.aero.body_drag import body_drag_for, body_drag_force
from ibis_pin.aero.polar import Polar

__all__ = [
    "AeroLoads",
    "BladeElementModel",
    "Polar",
    "StripLayout",
    "body_drag_for",
    "body_drag_force",
]
