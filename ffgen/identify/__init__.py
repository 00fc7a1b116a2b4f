"""System identification: test records -> frequency response -> rational Plant."""
