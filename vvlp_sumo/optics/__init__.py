"""Optics: TX radiation patterns (:mod:`.tx_patterns`) and the QRX response (:mod:`.qrx`)."""
