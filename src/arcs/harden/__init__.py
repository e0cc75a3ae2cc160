"""Hardening a victim: fine-tune it against the attackers found, then attack it again (``arcs harden``)."""
