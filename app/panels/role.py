"""The "Role" folder of one client's page: who controls the trial, the control token box to take over, and a
button that puts the 3D view back where the workbench first aimed it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hpt4m_app.panels import PanelHost


@dataclass
class RolePanel:
    text: Any  # the markdown line saying this client's role


def build(host: "PanelHost", client: Any) -> RolePanel:
    gui = client.gui
    with gui.add_folder("Role", order=-1000.0):
        text = gui.add_markdown(host.role_text(client.client_id))
        token = gui.add_text("Control token", initial_value="")
        take = gui.add_button("Take control")
        feedback = gui.add_markdown("", visible=False)
        reset_view = gui.add_button("Reset view")  # the view as first aimed (no tooltip: see engine.help_text)

    @take.on_click
    def _(_) -> None:
        typed, token.value = token.value, ""  # never left on the page in plain text
        if host.claim(client, typed):
            feedback.visible = False
            return
        feedback.content = ("<span style='color:#c92a2a'>**Wrong token.** It is printed where the workbench "
                            "started (`hpt4m serve`).</span>")
        feedback.visible = True
        client.add_notification("Wrong token", "The control token is printed where the workbench started.",
                                color="red", auto_close_seconds=5.0)

    @reset_view.on_click
    def _(_) -> None:
        host.reset_view(client)
    return RolePanel(text)
