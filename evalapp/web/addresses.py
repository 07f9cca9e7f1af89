"""The client's network address, as far as it can be believed, and the keyed hash the crowd limit counts by.

Behind a reverse proxy every request comes from the proxy's address; the client's is in ``X-Forwarded-For``, which
anyone can also send themselves. So the header is read only when the request came from a proxy named in
``TRUSTED_PROXIES`` (``EVALAPP_TRUSTED_PROXIES``: addresses or networks, comma-separated), and then from its right
end: the first address that is not itself a trusted proxy is the client (entries further left were written by the
client and are not believed). Why not werkzeug's ProxyFix: it trusts a number of hops from any sender, not named
proxies, so a server reached directly as well as through the proxy would believe anyone's header.
"""
from __future__ import annotations

import hashlib
import hmac
import ipaddress
from functools import lru_cache
from typing import Union

from flask import current_app, request

from ..errors import InvalidInput

Network = Union[ipaddress.IPv4Network, ipaddress.IPv6Network]


@lru_cache(maxsize=8)
def trusted_networks(setting: str) -> tuple[Network, ...]:
    """``TRUSTED_PROXIES`` parsed ("127.0.0.1, 10.0.0.0/8, ::1"); a malformed entry is an error naming it."""
    out = []
    for part in (p.strip() for p in setting.split(",")):
        if part:
            try:
                out.append(ipaddress.ip_network(part, strict=False))
            except ValueError:
                raise InvalidInput(f"EVALAPP_TRUSTED_PROXIES: {part[:60]!r} is not an address or network") from None
    return tuple(out)


def _trusted(address: str, networks: tuple[Network, ...]) -> bool:
    try:
        ip = ipaddress.ip_address(address.strip())
    except ValueError:
        return False
    return any(ip in n for n in networks)


def client_address() -> str:
    """The address this request's client is believed to have (see the module doc)."""
    networks = trusted_networks(str(current_app.config.get("TRUSTED_PROXIES") or ""))
    address = request.remote_addr or ""
    if not networks or not _trusted(address, networks):
        return address
    for hop in reversed(request.headers.get("X-Forwarded-For", "").split(",")):
        hop = hop.strip()
        if not hop:
            continue
        if not _trusted(hop, networks):
            return hop
        address = hop
    return address


def address_key(address: str) -> str:
    """A keyed hash of ``address`` (the instance's secret key): counted against, never stored as an address."""
    key = str(current_app.config["SECRET_KEY"]).encode()
    return hmac.new(key, f"client-address:{address}".encode(), hashlib.sha256).hexdigest()[:32]
