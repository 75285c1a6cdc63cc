"""Shared layer of the soccer stack: geometry, constants, domain types, message conversions, QoS, the RF protocol, recording tools."""
