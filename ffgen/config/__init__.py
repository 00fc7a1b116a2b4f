"""The design file: every TOML table declared once (:mod:`.schema`), read by one strict loader
(:mod:`.loader`, :mod:`.designfile`), and the one controller a file describes
(:mod:`.described`). This layer decides and returns typed values (the controller included);
writing reports and running the RTHS loop are the commands' to do."""
