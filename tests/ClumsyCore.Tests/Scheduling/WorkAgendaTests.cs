namespace ClumsyCore.Tests.Scheduling;

/// <summary>The shared worker's agenda on its own: deadline order, tolerance windows, stale entries, finished work.</summary>
public sealed class WorkAgendaTests
{
    /// <summary>A clock the test sets by hand.</summary>
    private sealed class HandClock
    {
        public long Now { get; set; }
    }

    /// <summary>A work that records when it ran and returns the next deadline its script gives.</summary>
    private sealed class ScriptedWork(string name, long sortKey, List<(string Name, long At)> log, HandClock clock, Func<int, long> next)
        : DriveWork(null, null, sortKey)
    {
        public int Runs { get; private set; }

        public override long Run(ref long now)
        {
            log.Add((name, clock.Now));
            return next(Runs++);
        }

        public override long Replan() => throw new InvalidOperationException("the agenda never replans");

        public override void Abort(Exception error) => throw new InvalidOperationException("the agenda never aborts");
    }

    private static (WorkAgenda Agenda, HandClock Clock, List<(string Name, long At)> Log) Make(long toleranceNs = 0)
    {
        var clock = new HandClock();
        return (new WorkAgenda(() => clock.Now, toleranceNs), clock, []);
    }

    [Fact]
    public void Without_a_tolerance_each_work_runs_when_its_own_deadline_has_come_in_deadline_order()
    {
        var (agenda, clock, log) = Make();
        var a = new ScriptedWork("a", 1, log, clock, _ => DriveWork.Finished);
        var b = new ScriptedWork("b", 2, log, clock, _ => DriveWork.Finished);
        agenda.Schedule(b, 300);
        agenda.Schedule(a, 100);

        Assert.Equal(100, agenda.NextWake());
        clock.Now = 99;
        agenda.RunDue();
        Assert.Empty(log);

        clock.Now = 100;
        agenda.RunDue();
        Assert.Equal([("a", 100L)], log);
        Assert.Equal(300, agenda.NextWake());

        clock.Now = 1000;
        agenda.RunDue();
        Assert.Equal([("a", 100L), ("b", 1000L)], log);
        Assert.Equal(long.MaxValue, agenda.NextWake());
        Assert.True(a.IsFinished);
        Assert.True(b.IsFinished);
    }

    [Fact]
    public void Works_due_at_one_instant_run_by_sort_key_whatever_order_they_were_filed_in()
    {
        var (agenda, clock, log) = Make();
        foreach (int key in new[] { 5, 1, 4, 2, 3 })
        {
            agenda.Schedule(new ScriptedWork($"w{key}", key, log, clock, _ => DriveWork.Finished), 50);
        }

        clock.Now = 50;
        agenda.RunDue();

        Assert.Equal(["w1", "w2", "w3", "w4", "w5"], log.Select(e => e.Name));
    }

    [Fact]
    public void Periodic_works_run_on_their_own_slots_and_in_phase_works_stay_together()
    {
        var (agenda, clock, log) = Make();
        var fast = new ScriptedWork("fast", 1, log, clock, i => (i + 1) * 20L);
        var slow = new ScriptedWork("slow", 2, log, clock, i => (i + 1) * 30L);
        agenda.Schedule(fast, 0);
        agenda.Schedule(slow, 0);

        while (clock.Now < 120)
        {
            clock.Now = agenda.NextWake();
            agenda.RunDue();
        }

        Assert.Equal(
            [("fast", 0L), ("slow", 0L), ("fast", 20L), ("slow", 30L), ("fast", 40L), ("fast", 60L), ("slow", 60L), ("fast", 80L), ("slow", 90L), ("fast", 100L), ("fast", 120L), ("slow", 120L)],
            log);
    }

    [Fact]
    public void With_a_tolerance_the_works_of_one_window_run_in_one_wake_up_never_early_and_at_most_the_tolerance_late()
    {
        var (agenda, clock, log) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("c", 3, log, clock, _ => DriveWork.Finished), 1150);
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, _ => DriveWork.Finished), 1000);
        agenda.Schedule(new ScriptedWork("b", 2, log, clock, _ => DriveWork.Finished), 1100);

        Assert.Equal(1400, agenda.NextWake()); // the first deadline + the tolerance
        clock.Now = 1149;
        agenda.RunDue();
        Assert.Empty(log); // the window's last deadline has not come: nothing runs early

        clock.Now = 1400;
        agenda.RunDue();
        Assert.Equal([("a", 1400L), ("b", 1400L), ("c", 1400L)], log);
    }

    [Fact]
    public void With_a_tolerance_deadlines_in_different_windows_are_separate_wake_ups()
    {
        var (agenda, clock, log) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, _ => DriveWork.Finished), 1000);
        agenda.Schedule(new ScriptedWork("b", 2, log, clock, _ => DriveWork.Finished), 5000);

        clock.Now = agenda.NextWake();
        agenda.RunDue();
        Assert.Equal([("a", 1400L)], log);
        Assert.Equal(5400, agenda.NextWake());
    }

    [Fact]
    public void Filing_a_work_again_makes_its_earlier_entry_stale()
    {
        var (agenda, clock, log) = Make();
        var w = new ScriptedWork("w", 1, log, clock, _ => DriveWork.Finished);
        agenda.Schedule(w, 100);
        agenda.Schedule(w, 300);

        clock.Now = 100;
        agenda.RunDue();
        Assert.Empty(log);

        clock.Now = 300;
        agenda.RunDue();
        Assert.Equal([("w", 300L)], log);
    }

    [Fact]
    public void An_idle_work_is_not_run_and_a_finished_one_is_never_run_again()
    {
        var (agenda, clock, log) = Make();
        var idle = new ScriptedWork("idle", 1, log, clock, _ => DriveWork.Finished);
        var done = new ScriptedWork("done", 2, log, clock, _ => DriveWork.Finished);
        agenda.Schedule(idle, 100);
        agenda.Reschedule(idle, DriveWork.Idle);
        agenda.Schedule(done, 100);
        agenda.Reschedule(done, DriveWork.Finished);

        clock.Now = 1000;
        agenda.RunDue();

        Assert.Empty(log);
        Assert.False(idle.IsFinished);
        Assert.True(done.IsFinished);
        Assert.Equal(long.MaxValue, agenda.NextWake());
    }

    [Fact]
    public void With_a_tolerance_a_work_never_waits_more_than_the_tolerance_for_a_later_deadline()
    {
        // 1000 and 1500 are more than the tolerance apart: they must not share a wake-up, or the first would run 500 late.
        var (agenda, clock, log) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, _ => DriveWork.Finished), 1000);
        agenda.Schedule(new ScriptedWork("b", 2, log, clock, _ => DriveWork.Finished), 1500);

        Assert.Equal(1400, agenda.NextWake());
        clock.Now = 1400;
        agenda.RunDue();
        Assert.Equal([("a", 1400L)], log);

        Assert.Equal(1900, agenda.NextWake());
        clock.Now = 1900;
        agenda.RunDue();
        Assert.Equal([("a", 1400L), ("b", 1900L)], log);
    }

    [Fact]
    public void With_a_tolerance_works_kept_in_their_window_run_next_time_in_deadline_order_never_early()
    {
        // a, b and c share the window of 1000 and come back at 1350, 1250 and 1210: one next window (1200-1399), in falling order.
        var (agenda, clock, log) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, i => i == 0 ? 1350 : DriveWork.Finished), 1000);
        agenda.Schedule(new ScriptedWork("b", 2, log, clock, i => i == 0 ? 1250 : DriveWork.Finished), 1000);
        agenda.Schedule(new ScriptedWork("c", 3, log, clock, i => i == 0 ? 1210 : DriveWork.Finished), 1000);

        clock.Now = 1000;
        agenda.RunDue();
        Assert.Equal([("a", 1000L), ("b", 1000L), ("c", 1000L)], log);
        Assert.Equal(1610, agenda.NextWake()); // the earliest (c's 1210) + the tolerance

        clock.Now = 1349;
        agenda.RunDue();
        Assert.Equal(3, log.Count); // a's 1350 has not come: nothing of the window runs early

        clock.Now = 1610;
        agenda.RunDue();
        Assert.Equal([("a", 1000L), ("b", 1000L), ("c", 1000L), ("c", 1610L), ("b", 1610L), ("a", 1610L)], log); // by deadline, not by sort key
        Assert.Equal(long.MaxValue, agenda.NextWake());
    }

    [Fact]
    public void With_a_tolerance_works_kept_at_one_deadline_run_next_time_by_sort_key()
    {
        // b (key 2) is due before a (key 1), so it runs first; both come back at 1300, where a must run first.
        var (agenda, clock, log) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("b", 2, log, clock, i => i == 0 ? 1300 : DriveWork.Finished), 1000);
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, i => i == 0 ? 1300 : DriveWork.Finished), 1100);

        clock.Now = 1100;
        agenda.RunDue();
        Assert.Equal([("b", 1100L), ("a", 1100L)], log);

        clock.Now = agenda.NextWake();
        agenda.RunDue();
        Assert.Equal([("b", 1100L), ("a", 1100L), ("a", 1700L), ("b", 1700L)], log);
    }

    [Fact]
    public void With_a_tolerance_works_filed_in_falling_deadline_order_run_in_deadline_order()
    {
        var (agenda, clock, log) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("late", 1, log, clock, _ => DriveWork.Finished), 1100);
        agenda.Schedule(new ScriptedWork("early", 2, log, clock, _ => DriveWork.Finished), 1000);

        Assert.Equal(1400, agenda.NextWake());
        clock.Now = 1400;
        agenda.RunDue();

        Assert.Equal(["early", "late"], log.Select(e => e.Name));
    }

    [Fact]
    public void A_work_filed_at_an_instant_whose_bucket_has_just_run_is_run_not_lost()
    {
        // The worker hands a new task over at the instant it has just run (its first deadline is now).
        var (agenda, clock, log) = Make();
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, _ => DriveWork.Finished), 100);
        clock.Now = 100;
        agenda.RunDue();
        Assert.Equal(long.MaxValue, agenda.NextWake());

        agenda.Schedule(new ScriptedWork("b", 2, log, clock, _ => DriveWork.Finished), 100);
        Assert.Equal(100, agenda.NextWake());
        agenda.RunDue();

        Assert.Equal([("a", 100L), ("b", 100L)], log);
    }

    [Fact]
    public void A_work_still_running_behind_one_that_finished_in_its_bucket_keeps_its_next_deadline()
    {
        var (agenda, clock, log) = Make();
        var done = new ScriptedWork("done", 1, log, clock, _ => DriveWork.Finished);
        var going = new ScriptedWork("going", 2, log, clock, i => i == 0 ? 200 : DriveWork.Finished);
        agenda.Schedule(done, 100);
        agenda.Schedule(going, 100);

        clock.Now = 100;
        agenda.RunDue();
        Assert.Equal(200, agenda.NextWake());
        clock.Now = 200;
        agenda.RunDue();

        Assert.Equal([("done", 100L), ("going", 100L), ("going", 200L)], log);
        Assert.True(going.IsFinished);
    }

    [Fact]
    public void A_work_replanned_earlier_never_runs_at_its_old_deadline_even_after_it_has_run_since()
    {
        // Planned for 300, then for 100 (a stop asks for it now, say): it runs at 100 and says 500; 300 is stale.
        var (agenda, clock, log) = Make();
        var w = new ScriptedWork("w", 1, log, clock, i => i == 0 ? 500 : DriveWork.Finished);
        agenda.Schedule(w, 300);
        agenda.Schedule(w, 100);

        while (agenda.NextWake() != long.MaxValue)
        {
            clock.Now = agenda.NextWake();
            agenda.RunDue();
        }

        Assert.Equal([("w", 100L), ("w", 500L)], log);
    }

    [Fact]
    public void A_work_replanned_earlier_by_the_worker_never_runs_at_its_old_deadline_even_after_it_has_run_since()
    {
        // The worker's way: Reschedule with what Replan returned (the first plan, then an urgent replan to 100).
        var (agenda, clock, log) = Make();
        var w = new ScriptedWork("w", 1, log, clock, i => i == 0 ? 500 : DriveWork.Finished);
        agenda.Reschedule(w, 300);
        agenda.Reschedule(w, 100);

        while (agenda.NextWake() != long.MaxValue)
        {
            clock.Now = agenda.NextWake();
            agenda.RunDue();
        }

        Assert.Equal([("w", 100L), ("w", 500L)], log);
    }

    [Fact]
    public void A_new_work_due_before_a_bucket_that_others_joined_runs_at_its_own_deadline()
    {
        // a runs at 0 and comes back at 100, where c already waits: a joins c's bucket. Then d is filed for 50.
        var (agenda, clock, log) = Make();
        agenda.Schedule(new ScriptedWork("c", 3, log, clock, _ => DriveWork.Finished), 100);
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, i => i == 0 ? 100 : DriveWork.Finished), 0);
        agenda.RunDue();
        agenda.Schedule(new ScriptedWork("d", 4, log, clock, _ => DriveWork.Finished), 50);

        Assert.Equal(50, agenda.NextWake());
        clock.Now = 50;
        agenda.RunDue();
        Assert.Equal([("a", 0L), ("d", 50L)], log);

        clock.Now = 100;
        agenda.RunDue();
        Assert.Equal([("a", 0L), ("d", 50L), ("a", 100L), ("c", 100L)], log);
    }

    [Fact]
    public void With_a_tolerance_a_deadline_near_the_end_of_time_wakes_at_the_last_timestamp_not_never()
    {
        var (agenda, _, _) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("w", 1, [], new HandClock(), _ => DriveWork.Finished), long.MaxValue - 100);

        Assert.Equal(long.MaxValue - 1, agenda.NextWake()); // MaxValue would mean "nothing planned"; the sum would overflow
    }

    [Fact]
    public void A_work_filed_for_an_instant_just_run_while_the_refiled_bucket_is_the_last_added_to_runs_at_its_own_deadline()
    {
        // a runs at 100 and comes back at 200: its bucket is filed again, under 200's window, and b joins it there.
        // c is then filed for 100 (handed over at the instant just run): it must not join the bucket of 200.
        var (agenda, clock, log) = Make();
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, i => i == 0 ? 200 : DriveWork.Finished), 100);
        clock.Now = 100;
        agenda.RunDue();
        agenda.Schedule(new ScriptedWork("b", 2, log, clock, _ => DriveWork.Finished), 200);
        agenda.Schedule(new ScriptedWork("c", 3, log, clock, _ => DriveWork.Finished), 100);

        Assert.Equal(100, agenda.NextWake());
        agenda.RunDue();
        Assert.Equal([("a", 100L), ("c", 100L)], log);

        clock.Now = 200;
        agenda.RunDue();
        Assert.Equal([("a", 100L), ("c", 100L), ("a", 200L), ("b", 200L)], log);
    }

    [Fact]
    public void With_a_tolerance_negative_deadlines_fall_in_windows_of_their_own_rounded_down_not_towards_zero()
    {
        // Windows of 200 ns: -150 is in [-200, 0), 150 in [0, 200). Sharing one would hold -150 back until 150 has come.
        var (agenda, clock, log) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("early", 1, log, clock, _ => DriveWork.Finished), -150);
        agenda.Schedule(new ScriptedWork("late", 2, log, clock, _ => DriveWork.Finished), 150);

        clock.Now = -150;
        agenda.RunDue();
        Assert.Equal([("early", -150L)], log);

        agenda.Schedule(new ScriptedWork("exact", 3, log, clock, _ => DriveWork.Finished), -200); // the first deadline of [-200, 0)
        agenda.Schedule(new ScriptedWork("before", 4, log, clock, _ => DriveWork.Finished), -350); // in [-400, -200)
        clock.Now = -350;
        agenda.RunDue();
        Assert.Equal([("early", -150L), ("before", -350L)], log);
        clock.Now = -200;
        agenda.RunDue();
        Assert.Equal([("early", -150L), ("before", -350L), ("exact", -200L)], log);
    }

    [Fact]
    public void With_a_tolerance_a_deadline_of_exactly_the_end_of_time_less_the_tolerance_still_runs()
    {
        // MinDeadline + tolerance is exactly long.MaxValue there: returned as it is, it meant "nothing planned" and the work never ran.
        var (agenda, clock, log) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("w", 1, log, clock, _ => DriveWork.Finished), long.MaxValue - 400);

        Assert.Equal(long.MaxValue - 1, agenda.NextWake());
        clock.Now = agenda.NextWake();
        agenda.RunDue();
        Assert.Equal([("w", long.MaxValue - 1)], log);
    }

    [Fact]
    public void A_work_whose_run_says_idle_is_not_run_again_until_it_is_filed_again()
    {
        var (agenda, clock, log) = Make();
        var w = new ScriptedWork("w", 1, log, clock, i => i == 0 ? DriveWork.Idle : DriveWork.Finished);
        agenda.Schedule(w, 100);

        clock.Now = 100;
        agenda.RunDue();
        Assert.Equal([("w", 100L)], log);
        Assert.Equal(long.MaxValue, agenda.NextWake()); // idle: nothing planned

        clock.Now = 1000;
        agenda.RunDue();
        Assert.Single(log);

        agenda.Schedule(w, 1000); // woken
        agenda.RunDue();
        Assert.Equal([("w", 100L), ("w", 1000L)], log);
        Assert.True(w.IsFinished);
    }

    [Fact]
    public void Works_due_at_one_instant_filed_in_falling_sort_key_order_run_by_sort_key()
    {
        var (agenda, clock, log) = Make();
        foreach (int key in new[] { 3, 2, 1 })
        {
            agenda.Schedule(new ScriptedWork($"w{key}", key, log, clock, _ => DriveWork.Finished), 50);
        }

        clock.Now = 50;
        agenda.RunDue();

        Assert.Equal(["w1", "w2", "w3"], log.Select(e => e.Name));
    }

    [Fact]
    public void A_work_filed_for_an_instant_after_one_for_another_instant_joins_the_first_works_of_its_own_instant_in_sort_key_order()
    {
        // a (key 2) and c (key 1) are due at 100, b at 200 is filed in between: c must join a's bucket, and run first.
        var (agenda, clock, log) = Make();
        agenda.Schedule(new ScriptedWork("a", 2, log, clock, _ => DriveWork.Finished), 100);
        agenda.Schedule(new ScriptedWork("b", 3, log, clock, _ => DriveWork.Finished), 200);
        agenda.Schedule(new ScriptedWork("c", 1, log, clock, _ => DriveWork.Finished), 100);

        clock.Now = 100;
        agenda.RunDue();
        Assert.Equal([("c", 100L), ("a", 100L)], log);
        Assert.Equal(200, agenda.NextWake());
    }

    [Fact]
    public void A_new_work_filed_at_the_instant_a_refiled_bucket_waits_for_joins_it_in_sort_key_order()
    {
        // a (key 2) runs at 100 and comes back at 200: its bucket is filed again under 200. b (key 1), new, is due at 200 too.
        var (agenda, clock, log) = Make();
        agenda.Schedule(new ScriptedWork("a", 2, log, clock, i => i == 0 ? 200 : DriveWork.Finished), 100);
        clock.Now = 100;
        agenda.RunDue();
        agenda.Schedule(new ScriptedWork("b", 1, log, clock, _ => DriveWork.Finished), 200);

        clock.Now = 200;
        agenda.RunDue();
        Assert.Equal([("a", 100L), ("b", 200L), ("a", 200L)], log);
    }

    [Fact]
    public void A_bucket_reused_for_another_instant_takes_no_work_due_at_its_old_one()
    {
        // a's bucket (100) is emptied and reused for b (300); c, due at 100 again, must not join b's bucket and wait for 300.
        var (agenda, clock, log) = Make();
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, _ => DriveWork.Finished), 100);
        clock.Now = 100;
        agenda.RunDue();
        agenda.Schedule(new ScriptedWork("b", 2, log, clock, _ => DriveWork.Finished), 300);
        agenda.Schedule(new ScriptedWork("c", 3, log, clock, _ => DriveWork.Finished), 100);

        Assert.Equal(100, agenda.NextWake());
        agenda.RunDue();
        Assert.Equal([("a", 100L), ("c", 100L)], log);

        clock.Now = 300;
        agenda.RunDue();
        Assert.Equal([("a", 100L), ("c", 100L), ("b", 300L)], log);
    }

    [Fact]
    public void With_a_tolerance_a_bucket_reused_for_a_later_window_forgets_the_deadlines_it_held()
    {
        // a's bucket is emptied at 1400 and reused for b at 5000: b's wake-up is its own deadline + the tolerance, not a's.
        var (agenda, clock, log) = Make(toleranceNs: 400);
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, _ => DriveWork.Finished), 1000);
        clock.Now = 1400;
        agenda.RunDue();
        agenda.Schedule(new ScriptedWork("b", 2, log, clock, _ => DriveWork.Finished), 5000);

        Assert.Equal(5400, agenda.NextWake());
    }

    [Fact]
    public void A_work_that_comes_back_due_at_time_zero_is_not_held_back_by_a_later_work_of_its_bucket()
    {
        // Both run at 0; a is due again at once (at 0), b at 10. a must run again now, not wait in a bucket for b's 10.
        var (agenda, clock, log) = Make();
        agenda.Schedule(new ScriptedWork("a", 1, log, clock, i => i == 0 ? 0 : DriveWork.Finished), 0);
        agenda.Schedule(new ScriptedWork("b", 2, log, clock, i => i == 0 ? 10 : DriveWork.Finished), 0);

        agenda.RunDue();
        Assert.Equal([("a", 0L), ("b", 0L), ("a", 0L)], log);
        Assert.Equal(10, agenda.NextWake());
    }

    [Fact]
    public void A_new_work_replanned_as_finished_is_marked_so_and_not_filed()
    {
        // The worker files what a new work's Replan says: Finished files nothing, so the worker has nothing to wake for.
        var (agenda, clock, log) = Make();
        var w = new ScriptedWork("w", 1, log, clock, _ => DriveWork.Finished);
        agenda.Reschedule(w, DriveWork.Finished);

        Assert.True(w.IsFinished);
        Assert.Equal(long.MaxValue, agenda.NextWake());
        agenda.RunDue();
        Assert.Empty(log);
    }

    [Fact]
    public void A_null_clock_is_refused()
    {
        var ex = Assert.Throws<ArgumentNullException>(() => new WorkAgenda(null!, 0));
        Assert.Equal("now", ex.ParamName);
    }

    [Fact]
    public void HasTolerance_is_whether_the_tolerance_is_above_zero()
    {
        Assert.False(new WorkAgenda(() => 0, 0).HasTolerance);
        Assert.True(new WorkAgenda(() => 0, 1).HasTolerance);
    }

    [Fact]
    public void A_negative_tolerance_is_refused()
    {
        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => new WorkAgenda(() => 0, -1));
        Assert.Equal("toleranceNs", ex.ParamName);
    }
}
