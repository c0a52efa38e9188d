from faceinspect.cli.main import main

raise SystemExit(main())
