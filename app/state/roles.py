"""Who may change the trial: one controlling client, the others watch read-only.

The first client to connect controls; whoever enters the control token printed at start-up takes over.
When the controller leaves, the longest-connected viewer takes over. Changes from Python (tests, the CLI)
have no client and always pass.
"""

from __future__ import annotations

import secrets
import threading
from typing import Optional


class Roles:
    def __init__(self, token: Optional[str] = None) -> None:
        self.token = token or secrets.token_urlsafe(6)
        self._lock = threading.Lock()
        self._clients: list[int] = []  # connected, oldest first
        self.controller: Optional[int] = None

    def connect(self, client_id: int) -> bool:
        """Register a client; True when it controls (it is the first)."""
        with self._lock:
            self._clients.append(client_id)
            if self.controller is None:
                self.controller = client_id
            return self.controller == client_id

    def disconnect(self, client_id: int) -> Optional[int]:
        """Forget a client; returns the new controller when control passed on."""
        with self._lock:
            if client_id in self._clients:
                self._clients.remove(client_id)
            if self.controller != client_id:
                return None
            self.controller = self._clients[0] if self._clients else None
            return self.controller

    def claim(self, client_id: int, token: str) -> bool:
        """Take control with the token; False (nothing changes) when it is wrong."""
        with self._lock:
            # bytes: compare_digest refuses str with non-ASCII characters (a client may type or send anything)
            if not isinstance(token, str) or not secrets.compare_digest(token.strip().encode(), self.token.encode()):
                return False
            self.controller = client_id
            return True

    def may_control(self, client_id: Optional[int]) -> bool:
        with self._lock:
            return client_id is None or client_id == self.controller

    @staticmethod
    def name(client_id: Optional[int]) -> str:
        return "python" if client_id is None else f"client {client_id}"
