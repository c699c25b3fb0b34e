"""Access token check for every HTTP request and WebSocket (a pure ASGI middleware).

When the API has a token, a request must carry ``Authorization: Bearer <token>``; a
WebSocket may give it as ``?token=<token>`` instead (browsers cannot set headers on
WebSockets). Refused HTTP requests get 401 with a message; refused WebSockets are
closed before the handshake completes (HTTP 403).
"""

from __future__ import annotations

import hmac
import json
from typing import Any
from urllib.parse import parse_qs


class TokenAuth:
    def __init__(self, app: Any, token: str) -> None:
        self.app = app
        self._token = token.encode()

    def _ok(self, scope: dict[str, Any]) -> bool:
        for name, value in scope.get("headers", []):
            if name == b"authorization":
                scheme, _, given = value.partition(b" ")
                if scheme.lower() == b"bearer" and hmac.compare_digest(given.strip(), self._token):
                    return True
        if scope["type"] == "websocket":
            query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
            for given in query.get("token", []):
                if hmac.compare_digest(given.encode(), self._token):
                    return True
        return False

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket") or self._ok(scope):
            await self.app(scope, receive, send)
            return
        if scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 1008, "reason": "access token required"})
            return
        body = json.dumps(
            {"detail": "access token required: send 'Authorization: Bearer <token>'"}
        ).encode()
        await send(
            {
                "type": "http.response.start",
                "status": 401,
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"www-authenticate", b"Bearer"),
                    (b"content-length", str(len(body)).encode()),
                ],
            }
        )
        await send({"type": "http.response.body", "body": body})
