"""Names of the kernels' integer codes, as written into Datasets and shown to users."""

#: Event kinds, indexed by the codes of ``sweep._kernels.events`` (as in
#: ``shared/reference/cases.json``).
EVENT_KINDS = (
    "start", "start_turn", "start_stick", "turn", "stick",
    "cross_l_up", "cross_l_down", "cross_0_up", "cross_0_down", "end", "release",
)

#: Run statuses (GUIDE section 3), indexed by the kernels' status codes.
STATUSES = ("escaped", "stuck", "creeping", "cycle_limit", "moving")
