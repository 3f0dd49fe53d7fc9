"""The venue's postal address of an IMDF archive (an ``address`` feature), as the operator gives it.

walk2map learns no addresses from walks; IMDF's venue must name one (``address_id``). ``w2m export
imdf`` takes it from ``--address``, ``--locality``, ``--country`` (and optionally ``--province``,
``--postal-code``); without them the archive has no ``address.geojson`` and the venue's
``address_id`` is null, which the specification does not allow (the command says so).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from w2m_core.errors import InvalidInputError

__all__ = ["VenueAddress"]

_COUNTRY = re.compile(r"^[A-Z]{2}$")
_PROVINCE = re.compile(r"^[A-Z]{2}-[A-Z0-9]{1,3}$")


@dataclass(frozen=True, slots=True)
class VenueAddress:
    """A postal address as IMDF's Address feature holds it.

    Attributes
    ----------
    address : the formatted street address, without a suite or unit ("Rämistrasse 101").
    locality : the city or town.
    country : ISO 3166-1 alpha-2 code ("CH").
    province : ISO 3166-2 subdivision code ("CH-ZH"), optional.
    postal_code : optional.
    """

    address: str
    locality: str
    country: str
    province: str | None = None
    postal_code: str | None = None

    def __post_init__(self) -> None:
        for name in ("address", "locality"):
            if not getattr(self, name).strip():
                raise InvalidInputError(f"the venue's {name} is empty")
        if not _COUNTRY.match(self.country):
            raise InvalidInputError(
                f"country {self.country!r}: give an ISO 3166-1 alpha-2 code such as CH or US"
            )
        if self.province is not None and not (
            _PROVINCE.match(self.province) and self.province.startswith(self.country + "-")
        ):
            raise InvalidInputError(
                f"province {self.province!r}: give an ISO 3166-2 code of {self.country}, such as {self.country}-ZH"
            )

    def properties(self) -> dict[str, Any]:
        """The ``properties`` of the Address feature (every key of the type, unknown ones null)."""
        return {
            "address": self.address,
            "unit": None,
            "locality": self.locality,
            "province": self.province,
            "country": self.country,
            "postal_code": self.postal_code,
            "postal_code_ext": None,
            "postal_code_vanity": None,
        }
