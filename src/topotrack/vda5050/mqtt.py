"""MQTT for the VDA 5050 clients (``topotrack agv``'s vehicles, ``topotrack fleet --broker``'s traffic
control): paho-mqtt, the ``vda5050`` extra, loaded when first needed."""

from __future__ import annotations

from typing import Any

from ..errors import TopotrackError

# Imported inside the functions that use them: the optional extra topotrack[vda5050] (paho) only where used.

__all__ = ["paho", "topic_root"]


def paho() -> Any:
    """``paho.mqtt.client``, or a one-line error naming the extra."""
    try:
        import paho.mqtt.client as mqtt
    except ImportError:
        raise TopotrackError("MQTT needs paho-mqtt: pip install 'topotrack[vda5050]'") from None
    return mqtt


def topic_root(interface: str, version: str, manufacturer: str, serial: str) -> str:
    """``interface/vMAJOR/manufacturer/serial`` (VDA 5050 2.x: ``uagv/v2/…``, 3.0: ``uagv/v3/…``)."""
    return f"{interface}/v{version.split('.')[0]}/{manufacturer}/{serial}"
