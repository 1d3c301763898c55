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
    public void A_negative_tolerance_is_refused()
    {
        var ex = Assert.Throws<ArgumentOutOfRangeException>(() => new WorkAgenda(() => 0, -1));
        Assert.Equal("toleranceNs", ex.ParamName);
    }
}
