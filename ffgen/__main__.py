from ffgen.cli import main

raise SystemExit(main())
