"""Contact tasks drawn: one figure per scenario (PNG) from its profile
(`kernel_drake.experiments.contact.contact_profile`): the normal force (the plant's contact
results) against the desired, with the contact instant, the loss of force and the breakthrough
marked; the tangential deviation of the tool point from its commanded path and the orientation
deviation; the smallest torque margin over the joints."""

from matplotlib.figure import Figure

from kernel_drake.viz.plots import save


def _mark(ax, profile) -> None:
    """Vertical lines at the contact instant, the breakthrough and the loss of force (when they happen)."""
    for key, label, color in (("t_c_s", "contact", "0.5"), ("broke_s", "gave way", "tab:red"),
                              ("lost_s", "force lost", "tab:purple")):  # fmt: skip
        if profile[key] >= 0:
            ax.axvline(profile[key], color=color, ls=":", lw=1, label=label)


def plot_contact(profile: dict, path, *, title: str) -> None:
    """The three panels of the module docstring against time, saved as a PNG at `path`."""
    fig = Figure(figsize=(8, 8), layout="constrained")
    force, deviation, margin = fig.subplots(3, 1, sharex=True)
    t = profile["t_s"]
    force.plot(t, profile["desired_N"], "k--", lw=1.2, label="desired")
    force.plot(t, profile["force_N"], lw=1.4, label="normal force (ContactResults)")
    _mark(force, profile)
    force.set_ylabel("normal force (N)")
    force.legend(fontsize=8, loc="best")
    deviation.plot(t, 1e3 * profile["tangential_m"], lw=1.4, label="tangential (mm, from the commanded path)")
    deviation.plot(t, 1e3 * profile["orientation_rad"], lw=1.4, label="orientation (mrad)")
    _mark(deviation, profile)
    deviation.set_ylabel("deviation (mm, mrad)")
    deviation.legend(fontsize=8, loc="best")
    margin.plot(t, profile["torque_margin"].min(axis=1), lw=1.4, label="smallest over the joints")
    margin.set_ylim(0.0, 1.05)
    margin.set_ylabel("torque margin 1 − |τ|/τ_max")
    margin.set_xlabel("time (s)")
    margin.legend(fontsize=8, loc="lower left")
    for ax in (force, deviation, margin):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    save(fig, path)
