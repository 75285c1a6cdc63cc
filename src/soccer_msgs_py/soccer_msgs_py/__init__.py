"""Shared layer of the soccer stack: geometry, camera, colours, domain types, message
conversions, topic names and QoS, the RF protocol, the CDR codec (wire/) and the node runner."""
