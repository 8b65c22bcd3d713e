"""The lab as a course: the student's kit made from the reference notebook
(:mod:`~mjwalker.course.notebooks`, :mod:`~mjwalker.course.kit`), the lab's questions and their
scoring (:mod:`~mjwalker.course.scoring`), the checks a student runs
(:mod:`~mjwalker.course.checks`), and the autograder (:mod:`~mjwalker.course.grading`), which runs
a student's code only in child processes (:mod:`~mjwalker.course.sandbox`)."""
