"""The licence and the citation: one licence (BSD-2-Clause) in LICENSE, pyproject.toml, every
FMU's modelDescription.xml (FMI 2.0 and 3.0) and the text inside every FMU; the paper cited by
its title and authors in CITATION.cff and the README."""
from __future__ import annotations

import re
import tomllib
import zipfile

import pytest
from fmpy import read_model_description

from conftest import FMI_VERSIONS, MODELS, ROOT, fmu_path

from fmu_build import package, xml_writer

SPDX = "BSD-2-Clause"
#: the clauses that make the text BSD-2-Clause (and not the 3-clause form with its endorsement clause)
CLAUSES = ("Redistributions of source code must retain the above copyright notice",
           "Redistributions in binary form must reproduce the above copyright notice")


#: the paper's title and authors (its LaTeX source's title and author commands)
TITLE = "Robust Tracking of Curvature-Constrained Paths for Uncertain Dubins Systems"
AUTHORS = ["Xingjian Xue", "Sze Zheng Yong"]


def test_license_file_is_bsd_2_clause_and_pyproject_names_it():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 2-Clause License")
    assert all(c in text for c in CLAUSES)
    assert "endorse or promote" not in text  # the third clause of BSD-3-Clause
    assert xml_writer.COPYRIGHT in text
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == SPDX and project["license-files"] == ["LICENSE"]


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_generated_model_descriptions_carry_copyright_and_license(version):
    for name in package.model_names():
        model = package.load(name)
        xml = (xml_writer.model_description_fmi2(model, package.compiled_sources(model, 2))
               if version == 2 else xml_writer.model_description_fmi3(model))
        head = re.search(r"<fmiModelDescription [^>]*>", xml).group(0)
        assert f'license="{SPDX}"' in head, name
        assert f'copyright="{xml_writer.COPYRIGHT}"' in head, name


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_every_built_fmu_states_and_carries_its_license(fmu_dir, version):
    text = (ROOT / "LICENSE").read_bytes()
    for model in MODELS:
        fmu = fmu_path(fmu_dir, model, version)
        md = read_model_description(str(fmu))  # fmpy reads both attributes of both versions
        assert (md.license, md.copyright) == (SPDX, xml_writer.COPYRIGHT), fmu.name
        with zipfile.ZipFile(fmu) as z:
            assert z.read("documentation/licenses/LICENSE.txt") == text, fmu.name


def test_citation_file_and_readme_cite_the_paper():
    title, authors = TITLE, AUTHORS
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(r"^cff-version: 1\.2\.0$", cff, re.M)
    assert re.search(rf"^license: {SPDX}$", cff, re.M)
    preferred = cff[cff.index("preferred-citation:"):]
    assert f'title: "{title}"' in preferred
    for author in authors:
        given, family = author.rsplit(" ", 1)
        assert re.search(rf"given-names: {given}\n\s+family-names: {family}", preferred), author
    readme = (ROOT / "README.md").read_text()
    cite = re.search(r"^## Cite\n(.*?)(?=^## )", readme, re.S | re.M).group(1)
    flat = " ".join(cite.replace(">", " ").split())
    assert title in flat and " and ".join(authors) in flat and "CITATION.cff" in cite
