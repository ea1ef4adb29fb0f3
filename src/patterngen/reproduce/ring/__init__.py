"""The ring showcase (``patterngen demo formation --ring N``): :mod:`.data` (design at N
through the block DFT, a push on one agent re-phasing the wave, locality, design time
against N) and :mod:`.figures`."""
