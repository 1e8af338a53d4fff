"""causes.py: the cause column and the findings section that
`python3 -m granheat_report.causes --apply REPORT.md` adds to a report leave
every measured number of the claims table as it was, give each FAIL row a
cause (and no other row one), and applying twice changes nothing more.

    /usr/bin/python3 -m unittest discover -s validation/tests -v"""
import os
import re
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from granheat_report import causes  # noqa: E402

REPORT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "report", "REPORT.md")
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def claims_rows(text):
    lines = text.split("\n")
    first, last = causes.claims_table_span(lines)
    return [causes.cells(ln) for ln in lines[first:last + 1]]


def without_cause(text):
    """The report as it was before --apply: cause column and findings section removed."""
    lines = text.split("\n")
    first, last = causes.claims_table_span(lines)
    if causes.cells(lines[first])[-1] == causes.COLUMN:
        for k in range(first, last + 1):
            cs = causes.cells(lines[k])[:-1]
            lines[k] = "|" + "|".join(cs) + "|" if k == first + 1 else causes.row(cs)
    if causes.FINDINGS_TITLE in lines:
        s = lines.index(causes.FINDINGS_TITLE)
        e = next(j for j in range(s + 1, len(lines)) if lines[j].startswith("## "))
        del lines[s:e]
    return "\n".join(lines)


class TestApply(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(REPORT) as f:
            cls.committed = f.read()
        cls.original = without_cause(cls.committed)
        cls.applied = causes.apply(cls.original)

    def test_numbers_of_the_claims_table_unchanged(self):
        before, after = claims_rows(self.original), claims_rows(self.applied)
        self.assertEqual(len(before), len(after))
        for b, a in zip(before, after):
            self.assertEqual(a[:-1], b)  # every original cell, text and numbers, as it was
            self.assertEqual(NUMBER.findall(" ".join(a[:-1])), NUMBER.findall(" ".join(b)))

    def test_each_fail_has_a_cause_and_no_other_row(self):
        rows = claims_rows(self.applied)
        self.assertEqual(rows[0][-1], causes.COLUMN)
        fails = 0
        for r in rows[2:]:
            if r[1].startswith("FAIL"):
                fails += 1
                self.assertIn("STUDIES.md#", r[-1], r[0])
                self.assertNotIn("no committed numbers", r[-1], r[0])
                self.assertIn("studies/", r[-1], r[0])
            else:
                self.assertEqual(r[-1], "", r[0])
        self.assertGreater(fails, 0)

    def test_every_fail_claim_of_the_report_has_an_entry(self):
        ids = {r[0] for r in claims_rows(self.original)[2:] if r[1].startswith("FAIL")}
        self.assertLessEqual(ids, set(causes.CAUSES))

    def test_idempotent_and_nothing_else_changes(self):
        self.assertEqual(causes.apply(self.applied), self.applied)
        self.assertEqual(without_cause(self.applied), self.original)
        self.assertIn(causes.FINDINGS_TITLE, self.applied)

    def test_committed_report_is_applied(self):
        self.assertEqual(self.committed, self.applied)

    def test_sections_linked_exist_in_studies_md(self):
        with open(os.path.join(os.path.dirname(REPORT), "STUDIES.md")) as f:
            headings = {ln[3:].strip() for ln in f if ln.startswith("## ")}
        for cid, (section, figure, _) in causes.CAUSES.items():
            self.assertIn(section, headings, cid)
            self.assertTrue(os.path.exists(os.path.join(os.path.dirname(REPORT), "studies", figure)), figure)


class TestStudyFits(unittest.TestCase):
    def test_kdirect_fit_recovers_a_known_law(self):
        from granheat_report.studies import kdirect_fits

        rows = []
        for k, z in enumerate([3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0]):
            r = 1 - 1.2 * z ** -2.0
            rows.append({"ratio_c1_mean": r, "ratio_c1_se": 1e-4, "ratio_c2_mean": r, "ratio_c2_se": 1e-4,
                         "h_cv_mean": 0.3 + 0.01 * k, "rattler_fraction_mean": 0.2 - 0.03 * k,
                         "floating_fraction_mean": 0.1 - 0.01 * k, "Z_mean": z})
        fits = kdirect_fits(rows)
        best = fits["1"]["best"]
        self.assertEqual(best["form"], "1 - A Z^p")
        self.assertAlmostEqual(best["coef"][0][1], 1.2, places=6)
        self.assertAlmostEqual(best["coef"][1][1], -2.0, places=6)
        self.assertLess(best["rms"], 1e-9)

    def test_isostatic_fit_recovers_a_known_law(self):
        from granheat_report.studies import about_six, isostatic_fit, isostatic_model

        rows = []
        for I in (1e-3, 3e-3, 1e-2, 3e-2, 0.1):
            for kap in (1e-4, 3e-4, 1e-3, 3e-3):
                z = isostatic_model((I, kap), 6.0, 12.0, 0.35, 9.0, 0.55)
                rows.append({"material.friction": 0.0, "loading.inertial_number": I, "loading.kappa": kap, "Z_mean": z})
        f = isostatic_fit(rows, 0.0, 6.0)
        for name, want in (("B", 12.0), ("b", 0.35), ("A", 9.0), ("a", 0.55)):
            self.assertAlmostEqual(f["params"][name][0], want, places=4)
        lo, hi = about_six(f, 1e-3)
        self.assertLess(lo, hi)

    def test_beta_aspect_text_from_a_fake_csv(self):
        from granheat_report.studies import text_beta_aspect

        rows = []
        for I in (0.1, 0.003):
            for aspect, beta in (("[1.0, 1.0, 1.0]", 47.0), ("[2.0, 1.0, 1.0]", 47.2), ("[1.0, 2.0, 1.0]", 46.9)):
                rows.append({"loading.inertial_number": I, "cell.aspect": aspect, "beta_sigma_mean": beta,
                             "beta_sigma_se": 0.3, "N1_mean": -0.05, "N1_se": 0.01, "N2_mean": 0.2, "N2_se": 0.01})
        text = "\n".join(text_beta_aspect(rows))
        self.assertIn("aspect 2:1:1", text)
        self.assertIn("not an artefact of the cubic cell", text)
        rows[1]["beta_sigma_mean"] = 49.0
        self.assertIn("depends on the periodic cell", "\n".join(text_beta_aspect(rows)))


if __name__ == "__main__":
    unittest.main()


class TestGenerator(unittest.TestCase):
    def test_full_report_renders_the_cause_column_and_findings(self):
        from granheat_report.claims import Claims
        from granheat_report.writer import claims_section

        claims = Claims()
        claims.add("5a", "Z about 6 at low friction", "Z = 4.98 ± 0.005", "|Z - 6| <= 0.5", "FAIL")
        claims.add("5b", "Z maximal at low friction", "max at mu = 0.1", "argmax mu <= 0.2", "PASS")
        full = "\n".join(claims_section(claims, with_causes=True))
        rows = claims_rows(full)
        self.assertEqual(rows[0][-1], causes.COLUMN)
        self.assertIn("STUDIES.md#isostatic", rows[2][-1])
        self.assertEqual(rows[3][-1], "")
        self.assertIn(causes.FINDINGS_TITLE, full)
        quick = "\n".join(claims_section(claims))
        self.assertNotIn(causes.COLUMN, claims_rows(quick)[0])
        self.assertNotIn(causes.FINDINGS_TITLE, quick)
