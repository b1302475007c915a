"""The UPed robot (Gurney et al., 2023) simulated in DART, and its dSpace hardware link."""
