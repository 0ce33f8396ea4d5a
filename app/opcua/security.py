"""Who may open an OPC UA session: anonymous on loopback only, else a user and password
(and, with a certificate, an encrypted channel). Shared by `serve --opcua` and
`virtual-plc`, so both refuse the same thing the same way."""

from __future__ import annotations

import hmac
import os
from dataclasses import dataclass
from pathlib import Path

from app.infra.access import is_loopback

PASSWORD_ENV = "DUALHOIST_OPCUA_PASSWORD"  # never on the command line: `ps` shows that


@dataclass(frozen=True)
class OpcCredentials:
    """user/password: None = anonymous (loopback only); cert/key: PEM or DER files that
    switch the endpoint to Basic256Sha256 Sign & Encrypt."""

    user: str | None = None
    password: str | None = None
    cert: Path | None = None
    key: Path | None = None

    @property
    def anonymous(self) -> bool:
        return self.user is None


def credentials_for(
    host: str, user: str | None, cert: str | None, key: str | None, flag: str = "--opcua"
) -> OpcCredentials:
    """The credentials a bind on `host` needs, checked before anything starts: off
    loopback a user (with $DUALHOIST_OPCUA_PASSWORD) is required. ValueError says what
    is missing, in one line."""
    password = os.environ.get(PASSWORD_ENV) or None
    if user is not None and not user.strip():
        raise ValueError(f"{flag}-user: must not be empty")
    if user is not None and password is None:
        raise ValueError(f"{flag}-user {user}: set the password in ${PASSWORD_ENV}")
    if user is None and not is_loopback(host):
        raise ValueError(
            f"{flag}: binding {host} (off loopback) needs credentials: --opcua-user NAME "
            f"with the password in ${PASSWORD_ENV} (and --opcua-cert/--opcua-key to encrypt)"
        )
    if (cert is None) != (key is None):
        raise ValueError(f"{flag}-cert and {flag}-key go together")
    paths = []
    for name, p in (("cert", cert), ("key", key)):
        if p is not None and not Path(p).is_file():
            raise ValueError(f"{flag}-{name} {p}: no such file")
        paths.append(Path(p) if p is not None else None)
    return OpcCredentials(user, password, *paths)


class PasswordUsers:
    """asyncua's user manager: one user, its password compared in constant time;
    anonymous sessions are refused (the server offers the Username token only)."""

    def __init__(self, user: str, password: str) -> None:
        self._user, self._password = user, password

    def get_user(self, iserver, username=None, password=None, certificate=None):  # noqa: ANN001
        from asyncua.crypto.permission_rules import User, UserRole

        if username is None or password is None:
            return None
        ok = hmac.compare_digest(str(username), self._user) and hmac.compare_digest(
            str(password), self._password
        )
        return User(role=UserRole.User, name=self._user) if ok else None


async def secure(server, creds: OpcCredentials) -> None:  # noqa: ANN001
    """Endpoint security for an asyncua Server before its init()'s start."""
    from asyncua import ua

    if creds.cert is not None:
        await server.load_certificate(str(creds.cert))
        await server.load_private_key(str(creds.key))
        server.set_security_policy([ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt])
    else:
        server.set_security_policy([ua.SecurityPolicyType.NoSecurity])
    server.set_identity_tokens(
        [ua.AnonymousIdentityToken] if creds.anonymous else [ua.UserNameIdentityToken]
    )
