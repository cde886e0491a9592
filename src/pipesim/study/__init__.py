"""The study of the paper: scenarios as data, validation runs, claims, figures, the report, the
reproduction and videos. Everything here builds on the public API below it (params, dynamics,
loads, controllers, plants, simulate); nothing below imports from here."""
