"""The physics passes of a time step (water, soil, soil–water coupling, walls); ``sph.compose`` picks and orders them."""
