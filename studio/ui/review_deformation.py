"""The Review tab's deformation statistics of one episode's STS stream.

On request (a button: it processes every tactile frame of the episode, ~0.3 s for 120
frames), shows the reference markers and pitch and, over the contact frames, the
typical and largest marker displacement in px and in dot pitches and the unmatched
share (:func:`backend.sts.stream.recording_deformation`), the figures that compare
a recording with the real sensor's (DESIGN.md section 4).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from backend import store as st
from backend.sts.errors import StsError
from backend.sts.statistics import REAL_STS
from backend.sts.stream import recording_deformation

if TYPE_CHECKING:
    from studio.ui.protocols import UiSession

PROMPT = "Press *Deformation statistics* to process this episode's tactile frames."


def describe(stats: dict[str, Any]) -> str:
    """Markdown of :func:`recording_deformation`'s result."""
    head = (
        f"{stats['tactile_frames']} tactile frames, {stats['reference_markers']} reference markers"
    )
    if not stats["contact_frames"]:
        return head + "; no contact frames, so no displacement statistics."
    p95, top, med = stats["disp_p95_pitch"], stats["disp_max_pitch"], stats["disp_median_pitch"]
    return (
        f"{head}, pitch {stats['pitch_px']:.2f} px. In {stats['contact_frames']} contact "
        f"frames: 95th-percentile displacement {stats['disp_p95_px']['median']:.2f} px = "
        f"**{p95['median']:.2f} pitch** (frames' median; up to {p95['max']:.2f}), median "
        f"{med['median']:.2f} pitch, largest {stats['disp_max_px']['max']:.2f} px = "
        f"**{top['max']:.2f} pitch**, unmatched {stats['unmatched']['median']:.0%} "
        f"(median). Real STS footage: {REAL_STS['p95_pitch'][0]:.2f}-"
        f"{REAL_STS['p95_pitch'][1]:.2f} pitch, largest ~{REAL_STS['max_pitch'][1]:.1f}, "
        f"{REAL_STS['unmatched'][0]:.0%}-{REAL_STS['unmatched'][1]:.0%} unmatched."
    )


class DeformationReview:
    """A button and a readout in the Review tab; :meth:`show` when an episode opens."""

    def __init__(self, gui: Any, session: UiSession) -> None:
        self.session = session
        self.episode_id: int | None = None
        with gui.add_folder("STS deformation", expand_by_default=False):
            self.button = gui.add_button("Deformation statistics", disabled=True)
            self.readout = gui.add_markdown(PROMPT)
        self.button.on_click(lambda _: self.compute())

    def show(self, episode_id: int | None) -> None:
        """Forget the last episode's figures; offer them for ``episode_id``."""
        self.episode_id = episode_id
        self.button.disabled = episode_id is None
        self.readout.content = PROMPT

    def compute(self) -> dict[str, Any] | None:
        """Process the open episode's STS frames and show the result (None on failure)."""
        if self.episode_id is None:
            return None
        try:
            steps = st.get_steps(
                self.session.store, episode_id=self.episode_id, images=True, cameras=("sts",)
            )
            frames = [
                (s.sts_mode, s.images["sts"], s.sts_reference) for s in steps if "sts" in s.images
            ]
            stats = recording_deformation(frames)  # type: ignore[arg-type]
        except (st.StoreError, StsError) as exc:
            self.session.error(exc, "Deformation statistics failed")
            return None
        self.readout.content = describe(stats)
        return stats
