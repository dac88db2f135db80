"""Fleet studies: availability metrics from run tables (:mod:`.availability`)."""
