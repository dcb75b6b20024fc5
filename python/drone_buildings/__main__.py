from drone_buildings.cli import main

raise SystemExit(main())
