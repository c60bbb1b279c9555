"""The workbench's GUI folders, built on each client's own page (viser's public per-client GUI, client.gui), so
that a viewer's page can have its controls greyed out while the controller's stay live.

Panels see the workbench through PanelHost, a narrow interface: the session (parameters, playback, events,
actions), the shared 3D scene, the role check, and the browser-side figures they show.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Optional, Protocol

from hpt4m_app.panels.common import ReadOnlyTwin

if TYPE_CHECKING:
    import numpy as np

    from hpt4m_app.scene import SceneView
    from hpt4m_app.session import Session
    from hpt4m_app.state.history import YawHistory
    from hpt4m_app.state.views import View


class PanelHost(Protocol):
    """What a panel may use of the workbench."""

    session: "Session"
    scene: "SceneView"
    yaw: "YawHistory"
    update_rate: float  # browser updates a second
    stopped: bool

    def allowed(self, event: Any, what: str) -> bool:
        """The event's client controls the trial; a viewer's event is refused with a notice."""

    def who(self, client_id: Optional[int]) -> str:
        """The name events use for a client."""

    def set_layer(self, name: str, on: bool, *, client_id: Optional[int] = None) -> None:
        """Show or hide a 3D layer on every page."""

    def show_person(self, person: int, on: bool, *, client_id: Optional[int] = None) -> None:
        """Draw or hide one person's heat layer on every page."""

    def render(self) -> "np.ndarray":
        """The 3D view as a browser draws it (raises when none answers)."""

    def claim(self, client: Any, token: str) -> bool:
        """Hand control to `client` when `token` is right."""

    def role_text(self, client_id: int) -> str:
        """The Role folder's line for this client."""

    def reset_view(self, client: Any) -> None:
        """Put this client's 3D view back where the workbench first aimed it."""


class ClientPanels:
    """Every folder of one client's page, and its controls that only the controller may use."""

    def __init__(self, host: PanelHost, client: Any) -> None:
        from hpt4m_app.panels import actions, camera, display, engine, people, playback, role, status

        gui = client.gui
        self.gated: list[Any] = []  # handles greyed out while this client only watches
        self._unbind: list[Callable[[], None]] = []
        self.role = role.build(host, client)
        # the controls first, so Status and Events below them can never push them about
        self.playback = playback.build(host, gui, self.gated)
        self.model_message = engine.build(host, gui, self.gated, self._unbind)
        self.status = status.build(host, gui)
        self.layers, self.heat_color = display.build(host, gui, self.gated, self._unbind)
        self.people = people.build(host, gui, self.gated)
        actions.build(host, gui, self.gated)
        self.camera = camera.build(host, gui)
        self.twins = [h for h in self.gated if isinstance(h, ReadOnlyTwin)]

    def set_control(self, controls: bool, text: str) -> None:
        """This client controls the trial now, or only watches: its controls live or greyed out."""
        for handle in self.gated:
            if isinstance(handle, ReadOnlyTwin):  # a slider: a viewer sees its value as text instead
                handle.set_control(controls)
            elif handle.disabled == controls:
                handle.disabled = not controls
        self.role.text.content = text

    def show_layer(self, name: str, on: bool) -> None:
        handle = self.layers.get(name)
        if handle is not None and handle.value != on:
            handle.value = on

    def update(self, view: "View", frame_index: int, *, panels_too: bool, plot: bool = True) -> None:
        self.playback.update(frame_index)
        for twin in self.twins:
            twin.refresh()
        if panels_too:
            self.camera.update(view)
            self.status.update(view, plot=plot)
            self.people.update(view)
            self.heat_color.update(view)

    def close(self) -> None:
        """The page has gone: stop following the parameters."""
        for unbind in self._unbind:
            unbind()
        self._unbind.clear()
