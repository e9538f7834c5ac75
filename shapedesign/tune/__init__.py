"""From a measured printer spectrum to the best shaper its firmware can load."""
