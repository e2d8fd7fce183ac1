"""MAVLink 2 signing keys: where they come from and how a link applies them.

Key format (file contents or environment variable value, surrounding whitespace ignored):
exactly 64 hexadecimal digits are the raw 32-byte secret key; any other non-empty text is a
passphrase and the key is its SHA-256 digest, the same rule MAVProxy's ``signing setup
<passphrase>`` uses, so a ground station set up with the same passphrase interoperates.
"""

from __future__ import annotations

import hashlib
import os
import re
import time
from pathlib import Path
from typing import Any

import msgspec

from links.errors import LinkConfigurationError

DEFAULT_KEY_ENV = "HILBENCH_MAVLINK_KEY"
"""Environment variable read by :func:`load_signing_key` when no file is given."""

_HEX_KEY = re.compile(r"[0-9a-fA-F]{64}")
_SIGNING_EPOCH_UNIX_S = 1_420_070_400  # 2015-01-01T00:00:00Z, MAVLink signing time origin


class SigningConfig(msgspec.Struct, frozen=True):
    """Signing for one link: the 32-byte key and the link ID stamped on outgoing packets.

    When a link has a ``SigningConfig``, every outgoing packet is signed and every incoming
    packet without a valid signature is refused and counted.
    """

    key: bytes
    link_id: int = 0

    def __post_init__(self) -> None:
        if len(self.key) != 32:
            raise LinkConfigurationError(f"signing key: 32 bytes needed, got {len(self.key)}")
        if not 0 <= self.link_id <= 255:
            raise LinkConfigurationError(f"MAVLink signing link_id must be 0..255: {self.link_id}")


def key_from_text(text: str, source: str) -> bytes:
    """Turn key text into a 32-byte key: 64 hex digits verbatim, else SHA-256 of a passphrase."""
    stripped = text.strip()
    if not stripped:
        raise LinkConfigurationError(f"MAVLink signing key in {source} is empty")
    if _HEX_KEY.fullmatch(stripped):
        return bytes.fromhex(stripped)
    return hashlib.sha256(stripped.encode("utf-8")).digest()


def load_signing_key(path: Path | None = None, env_var: str = DEFAULT_KEY_ENV) -> bytes:
    """Read the key from ``path`` if given, else from the environment variable ``env_var``."""
    if path is not None:
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise LinkConfigurationError(f"cannot read MAVLink signing key file {path}") from exc
        return key_from_text(text, str(path))
    value = os.environ.get(env_var)
    if value is None:
        raise LinkConfigurationError(f"MAVLink signing key: environment variable {env_var} unset")
    return key_from_text(value, f"${env_var}")


def signing_timestamp_now() -> int:
    """Current MAVLink signing timestamp: 10 µs units since 2015-01-01 UTC."""
    return int(max(time.time() - _SIGNING_EPOCH_UNIX_S, 0.0) * 100_000)


def apply_signing(mav: Any, config: SigningConfig) -> None:
    """Arm a pymavlink ``MAVLink`` object: sign outgoing, refuse all unsigned incoming."""
    mav.signing.secret_key = config.key
    mav.signing.link_id = config.link_id
    mav.signing.sign_outgoing = True
    mav.signing.allow_unsigned_callback = None
    mav.signing.timestamp = signing_timestamp_now()
