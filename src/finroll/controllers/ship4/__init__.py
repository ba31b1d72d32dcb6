"""Controllers of the container ship (the ``ship4`` plant family, :mod:`finroll.plant.son_nomoto`).

:mod:`.problem` (what they may know: :class:`~.problem.ShipControlProblem`), :mod:`.base`
(their base class), :mod:`.common` (Nomoto model, heading PID law, LQ, band-separation
filters), and one module per formulation: :mod:`.autopilot` (``heading-pid``), :mod:`.lq`
(``heading-lq``, ``rrd-lq``), :mod:`.fins` (``fins-lq``), :mod:`.mpc` (``rrd-mpc``,
``rrd-fins-mpc``), :mod:`.nmpc` (``rrd-nmpc``, its NLP in :mod:`.nmpc_nlp`), :mod:`.nmpc_rti`
(``rrd-nmpc-rti``); :mod:`finroll.controllers.catalog` lists them
and :mod:`.checker` is their conformance check.
"""
