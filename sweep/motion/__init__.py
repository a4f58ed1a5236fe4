"""One run: the checks of its settings (``checks``), the simulation (``simulation``) and
its cycle metrics (``metrics``); below everything that runs many cases."""
