"""The benchmark of the iSM against the controllers users pick instead (``ism-cosim
benchmark``): every controller tuned with the same budget on the same training set, then run on
a held-out set (docs/rivals.md)."""
