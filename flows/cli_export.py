"""``w2m export imdf`` and ``w2m export gpkg``: a building's current plans as an IMDF archive or a GeoPackage.

Both read the plan database of ``W2M_DATABASE_URL`` (or the default SQLite file), take the georeferenced
rooms of one building that have a plan, and list the rooms they leave out on stderr. Exit status 0 on
success; 2 on bad input (an unknown or ambiguous building, a building with nothing to export, an
``--out`` that is a folder or the database itself), with a one-line error naming it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from flows.cli_common import console, err_console, exit_code, fail, user_errors
from w2m_core.errors import W2MError

if TYPE_CHECKING:
    from storage.imdf import BuildingExport, ExportSummary

Writer = Callable[["BuildingExport", Path | None], "ExportSummary"]
"""Writes an export; gets the building and the database file the export must not overwrite."""

export_app = typer.Typer(
    no_args_is_help=True,
    rich_markup_mode=None,
    help="A building's current plans out to standard GIS files (IMDF, GeoPackage).",
)

BuildingOption = Annotated[str, typer.Option(help="the building to export (its name)")]
SiteOption = Annotated[
    str | None, typer.Option(help="the site of the building, where the name is in several sites")
]


def _export(building: str, site: str | None, what: str, write: Writer) -> None:
    """Load the building, ``write`` it and report; a W2MError exits with its message (2: bad input)."""
    from storage.export_files import database_path
    from storage.imdf import load_building
    from storage.repository import Repository

    try:
        with Repository.open() as repo:
            export = load_building(repo, building, site)
            summary = write(export, database_path(repo))
    except W2MError as exc:
        fail(str(exc), exit_code(exc))
    for room in summary.left_out:
        err_console.print(
            f"w2m: left out room {room.room_key}: {room.reason}",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
    counts = ", ".join(f"{n} {name}" for name, n in summary.counts.items())
    console.print(
        f"wrote {summary.path} ({what} of {export.building!r}, site {export.site!r}): {counts}; "
        f"{len(summary.left_out)} room(s) left out",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )


@export_app.command("imdf")
def export_imdf(
    building: BuildingOption,
    out: Annotated[Path, typer.Option(help="the IMDF archive to write (a .zip)")],
    site: SiteOption = None,
    venue_category: Annotated[
        str, typer.Option(help="the IMDF category of the venue (the site), e.g. university, businesscampus")
    ] = "businesscampus",
    address: Annotated[
        str | None, typer.Option(help="the venue's street address, e.g. 'Rämistrasse 101'")
    ] = None,
    locality: Annotated[str | None, typer.Option(help="the venue's city or town")] = None,
    country: Annotated[
        str | None, typer.Option(help="the venue's country, ISO 3166-1 alpha-2 (CH, US)")
    ] = None,
    province: Annotated[str | None, typer.Option(help="ISO 3166-2 subdivision (CH-ZH), optional")] = None,
    postal_code: Annotated[str | None, typer.Option(help="postal code, optional")] = None,
) -> None:
    """An IMDF archive (manifest.json, address, venue, building, footprint, level, unit, opening, fixture, anchor).

    IMDF wants the venue's postal address (--address, --locality, --country); without them the archive
    has no address and the venue's address_id is null, as the command then warns.
    """
    from storage.imdf import write_imdf
    from storage.imdf_address import VenueAddress

    given = [v for v in (address, locality, country) if v is not None]
    venue_address = None
    if given:
        if len(given) < 3:
            fail("--address, --locality and --country go together: give all three (IMDF needs each)")
        with user_errors("--address"):
            venue_address = VenueAddress(address or "", locality or "", country or "", province, postal_code)

    def write(export: BuildingExport, db: Path | None) -> ExportSummary:
        return write_imdf(export, out, venue_category=venue_category, protected=[db], address=venue_address)

    _export(building, site, "IMDF 1.0.0", write)
    if venue_address is None:
        err_console.print(
            "w2m: warning: no venue address (--address, --locality, --country): the archive's venue has a "
            "null address_id, which IMDF does not allow; add them before submitting it",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )


@export_app.command("gpkg")
def export_gpkg(
    building: BuildingOption,
    out: Annotated[Path, typer.Option(help="the GeoPackage to write (a .gpkg)")],
    site: SiteOption = None,
) -> None:
    """A GeoPackage in WGS84 (EPSG:4326): layers units, doors, furniture and walls."""
    from storage.gpkg import write_gpkg

    def write(export: BuildingExport, db: Path | None) -> ExportSummary:
        return write_gpkg(export, out, protected=[db])

    _export(building, site, "GeoPackage", write)
