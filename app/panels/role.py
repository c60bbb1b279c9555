"""The "Role" folder of one client's page: who controls the trial, and the control token box to take over."""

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

    @take.on_click
    def _(_) -> None:
        if not host.claim(client, token.value):
            client.add_notification("Wrong token", "The control token is printed where the workbench started.",
                                    color="red", auto_close_seconds=5.0)
    return RolePanel(text)
