namespace ClumsyCore.Tests.Scheduling;

/// <summary>Runs alone: the default spin's budget is process-wide, so no other test may hold part of it meanwhile.</summary>
[CollectionDefinition(Name, DisableParallelization = true)]
public sealed class DefaultSpinGroup
{
    /// <summary>The collection's name.</summary>
    public const string Name = "DefaultSpin";
}

/// <summary>The default spin: 1 % of the interval, at most 200 µs, within 10 % of a core for all tasks together.</summary>
[Collection(DefaultSpinGroup.Name)]
public sealed class DefaultSpinTests
{
    [Theory]
    [InlineData(20.0, null, 200.0)] // 1 % of 20 ms
    [InlineData(5.0, null, 50.0)] // 1 % of 5 ms
    [InlineData(1000.0, null, 200.0)] // capped at 200 µs
    [InlineData(20.0, 0.0, 0.0)] // explicit: never spin
    [InlineData(20.0, 3000.0, 3000.0)] // explicit
    public void Spin_DefaultIsOnePercentOfTheIntervalAtMost200us_OrWhatTheOptionsSay(double intervalMs, double? spinUs, double expectedUs)
    {
        var options = new DriveTaskOptions
        {
            Clock = DriveClock.RealTime,
            Interval = TimeSpan.FromMilliseconds(intervalMs),
            Spin = spinUs is double us ? TimeSpan.FromMicroseconds(us) : null,
        };

        bool adaptive = LoopSpin.Adaptive;
        LoopSpin.Adaptive = false; // the start value, not what earlier tasks of this process were advised
        try
        {
            var task = DriveTask.WaitDriveTaskBegin(new Probe(DriveClock.RealTime).Movement(1), options);
            Assert.Equal(0, task.Wait());

            Assert.Equal(TimeSpan.FromMicroseconds(expectedUs), task.Spin);
        }
        finally
        {
            LoopSpin.Adaptive = adaptive; // put back, not forced to true: a wrong default stays visible
        }
    }

    [Fact]
    public void A_new_task_starts_with_the_spin_last_advised_in_the_process_within_its_own_bound()
    {
        long saved = LoopSpin.LastAdviceNs;
        LoopSpin.LastAdviceNs = 80_000;
        try
        {
            DriveTask at20 = DriveTask.WaitDriveTaskBegin(new Probe(DriveClock.RealTime).Movement(1), new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(20) });
            Assert.Equal(0, at20.Wait());
            Assert.Equal(TimeSpan.FromMicroseconds(80), at20.Spin);

            DriveTask at2 = DriveTask.WaitDriveTaskBegin(new Probe(DriveClock.RealTime).Movement(1), new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(2) });
            Assert.Equal(0, at2.Wait());
            Assert.Equal(TimeSpan.FromMicroseconds(50), at2.Spin); // 2.5 % of 2 ms
        }
        finally
        {
            LoopSpin.LastAdviceNs = saved;
        }
    }

    [Fact]
    public void DefaultSpin_AllRunningTasksTogetherStayWithinTenPercentOfACore_AndTheShareComesBack()
    {
        Assert.Equal(0, LoopSpin.InUsePpm); // nothing else holds part of the budget
        static IEnumerable<bool> Forever()
        {
            while (true)
            {
                yield return true;
            }
        }

        var options = new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(20) };
        var tasks = new List<DriveTask>();
        bool adaptive = LoopSpin.Adaptive;
        LoopSpin.Adaptive = false; // the spins stay as granted at the start, however slowly this test runs
        try
        {
            for (int i = 0; i < 11; i++)
            {
                tasks.Add(DriveTask.WaitDriveTaskBegin(Forever(), options)); // 200 µs of 20 ms = 1 % each
            }

            Assert.All(tasks.Take(10), t => Assert.Equal(TimeSpan.FromMicroseconds(200), t.Spin));
            Assert.Equal(TimeSpan.Zero, tasks[10].Spin); // the budget (10 %) is used up
            Assert.Equal(LoopSpin.BudgetPpm, LoopSpin.InUsePpm);

            tasks[0].Stop();
            Assert.Throws<DriveStoppedException>(() => tasks[0].Wait());
            Assert.Equal(LoopSpin.BudgetPpm - 10_000, LoopSpin.InUsePpm);
            tasks.Add(DriveTask.WaitDriveTaskBegin(Forever(), options));
            Assert.Equal(TimeSpan.FromMicroseconds(200), tasks[^1].Spin); // the share came back
        }
        finally
        {
            StopAll(tasks);

            LoopSpin.Adaptive = adaptive; // put back, not forced to true: a wrong default stays visible
        }

        Assert.Equal(0, LoopSpin.InUsePpm);
    }

    [Fact]
    public void An_adapted_spin_gives_share_back_at_once_and_takes_no_more_than_the_budget_has_left()
    {
        Assert.Equal(0, LoopSpin.InUsePpm);
        var options = new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(20) };
        var tasks = new List<DriveTask>();
        bool adaptive = LoopSpin.Adaptive;
        LoopSpin.Adaptive = false; // only this test applies advice
        try
        {
            for (int i = 0; i < 10; i++)
            {
                tasks.Add(DriveTask.WaitDriveTaskBegin(Forever(), options)); // 200 µs of 20 ms = 1 % each: the budget is full
            }

            Assert.Equal(LoopSpin.BudgetPpm, LoopSpin.InUsePpm);

            tasks[0].SpinControl!.Apply(50_000); // a quiet host: 50 µs
            Assert.Equal(TimeSpan.FromMicroseconds(50), tasks[0].Spin);
            Assert.Equal(LoopSpin.BudgetPpm - 7_500, LoopSpin.InUsePpm);

            tasks[1].SpinControl!.Apply(400_000); // wants 2 %: 1 % held + 0.375 % left in the budget
            Assert.Equal(TimeSpan.FromMicroseconds(350), tasks[1].Spin);
            Assert.Equal(LoopSpin.BudgetPpm, LoopSpin.InUsePpm);

            tasks[2].SpinControl!.Apply(300_000); // nothing left: keeps what it holds
            Assert.Equal(TimeSpan.FromMicroseconds(200), tasks[2].Spin);
            Assert.Equal(LoopSpin.BudgetPpm, LoopSpin.InUsePpm);
        }
        finally
        {
            StopAll(tasks);

            LoopSpin.Adaptive = adaptive; // put back, not forced to true: a wrong default stays visible
        }

        Assert.Equal(0, LoopSpin.InUsePpm); // every adapted share came back
    }

    [Fact]
    public void Dedicated_loops_ask_for_SCHED_FIFO_by_default_and_at_most_32_of_them_hold_it_at_once()
    {
        Assert.Equal(DriveThreadPriority.RealTime, new DriveTaskOptions().Priority);
        int before = ThreadTuning.FifoLoops; // a thread another test left blocked (on purpose) may hold a place
        bool mayFifo = LinuxNative.IsSupported && LinuxNativeTests.OnNewThread(() => LinuxNative.TrySetThreadFifo(ThreadTuning.LoopFifoPriority));
        var options = new DriveTaskOptions { Clock = DriveClock.RealTime, Interval = TimeSpan.FromMilliseconds(20), Spin = TimeSpan.Zero };
        var tasks = new List<DriveTask>();
        try
        {
            for (int i = 0; i < ThreadTuning.MaxFifoLoops + 4; i++)
            {
                tasks.Add(DriveTask.WaitDriveTaskBegin(Forever(), options));
            }

            Assert.All(tasks, t => Assert.True(SpinWait.SpinUntil(() => t.Statistics.Ticks > 0, TimeSpan.FromSeconds(30)), $"{t.Name} never ticked"));
            GrantedPriority[] granted = [.. tasks.Select(t => t.Statistics.Priority)];
            int fifo = granted.Count(g => g == GrantedPriority.RealTime);
            Assert.Equal(before + fifo, ThreadTuning.FifoLoops);
            Assert.Equal(mayFifo && before < ThreadTuning.MaxFifoLoops, fifo > 0); // where the process may have SCHED_FIFO, loops get it
            if (fifo > 0)
            {
                // The process may have SCHED_FIFO: the first ones got it up to 32 in all, the rest fell back to a nice value, and say so.
                Assert.Equal(ThreadTuning.MaxFifoLoops, before + fifo);
                Assert.All(granted, g => Assert.True(g is GrantedPriority.RealTime or GrantedPriority.Raised, g.ToString()));
            }
            else
            {
                Assert.All(granted, g => Assert.True(g is GrantedPriority.Raised or GrantedPriority.Refused, g.ToString()));
            }
        }
        finally
        {
            StopAll(tasks);
        }

        Assert.Equal(before, ThreadTuning.FifoLoops); // every place came back when its thread ended
    }

    [Fact]
    public void A_long_intervals_default_spin_starts_at_the_remembered_advice_but_at_most_2_ms()
    {
        Assert.Equal(0, LoopSpin.InUsePpm);
        long saved = LoopSpin.LastAdviceNs;
        LoopSpin.LastAdviceNs = 3_000_000;
        LoopSpin spin = LoopSpin.Default(TimeSpan.FromMilliseconds(100)); // 2.5 % of 100 ms is 2.5 ms: the 2 ms cap applies
        try
        {
            Assert.Equal(0, spin.Ns); // nothing is granted before Take
            spin.Take();

            Assert.Equal(2_000_000, spin.Ns);
            Assert.Equal(20_000, LoopSpin.InUsePpm); // 2 ms of 100 ms
        }
        finally
        {
            spin.Return();
            LoopSpin.LastAdviceNs = saved;
        }

        Assert.Equal(0, LoopSpin.InUsePpm);
    }

    [Fact]
    public void A_default_spin_follows_the_advice_of_its_wake_ups_and_the_process_remembers_it()
    {
        Assert.Equal(0, LoopSpin.InUsePpm);
        Assert.True(LoopSpin.Adaptive); // the default: only the budget's own tests turn it off, and they put it back
        long saved = LoopSpin.LastAdviceNs;
        LoopSpin.LastAdviceNs = 0;
        LoopSpin spin = LoopSpin.Default(TimeSpan.FromMilliseconds(20));
        try
        {
            spin.Take();
            Assert.Equal(200_000, spin.Ns); // 1 % of 20 ms before any advice

            // A quiet host: the first advice, after 64 wake-ups, is shorter and gives share back.
            long quiet = SpinAdvisor.BucketUpperBound(30_000) + SpinAdvisor.MarginNs;
            for (int i = 1; i < SpinAdvisor.FirstAdviceAfter; i++)
            {
                spin.Observe(30_000);
            }

            Assert.Equal(200_000, spin.Ns);
            Assert.Equal(0, LoopSpin.LastAdviceNs);
            spin.Observe(30_000);
            Assert.Equal(quiet, spin.Ns);
            Assert.Equal(quiet, LoopSpin.LastAdviceNs);
            Assert.Equal(quiet * 1_000_000 / 20_000_000, LoopSpin.InUsePpm);

            // Then a noisier one: the next advice is longer, and the budget has room for all of it.
            long noisy = SpinAdvisor.BucketUpperBound(300_000) + SpinAdvisor.MarginNs;
            for (int i = 0; i < SpinAdvisor.AdviceEvery; i++)
            {
                spin.Observe(300_000);
            }

            Assert.Equal(noisy, spin.Ns); // as advised, not rounded to the budget's millionths
            Assert.Equal(noisy, LoopSpin.LastAdviceNs);
            Assert.Equal(noisy * 1_000_000 / 20_000_000, LoopSpin.InUsePpm);

            // Wake-ups later than the loop's bound: the advice stops at 2.5 % of the interval.
            for (int i = 0; i < 4 * SpinAdvisor.AdviceEvery; i++)
            {
                spin.Observe(5_000_000);
            }

            Assert.Equal(500_000, spin.Ns);
            Assert.Equal(25_000, LoopSpin.InUsePpm);
        }
        finally
        {
            spin.Return();
            LoopSpin.LastAdviceNs = saved;
        }

        Assert.Equal(0, LoopSpin.InUsePpm);
    }

    [Fact]
    public void A_fixed_spin_takes_nothing_from_the_budget_and_ignores_the_wake_ups()
    {
        Assert.Equal(0, LoopSpin.InUsePpm);
        long saved = LoopSpin.LastAdviceNs;
        LoopSpin spin = LoopSpin.Fixed(TimeSpan.FromMicroseconds(300), TimeSpan.FromMilliseconds(20));
        try
        {
            Assert.Equal(300_000, spin.Ns);
            spin.Take();
            Assert.Equal(0, LoopSpin.InUsePpm);
            for (int i = 0; i < SpinAdvisor.FirstAdviceAfter + SpinAdvisor.AdviceEvery; i++)
            {
                spin.Observe(5_000_000);
            }

            Assert.Equal(300_000, spin.Ns);
            Assert.Equal(saved, LoopSpin.LastAdviceNs);
        }
        finally
        {
            spin.Return();
        }

        Assert.Equal(0, LoopSpin.InUsePpm);
        Assert.Equal(300_000, spin.Ns);
    }

    [Fact]
    public void An_advice_within_the_share_held_is_applied_exactly_and_with_the_budget_full_a_longer_one_leaves_the_spin_as_it_was()
    {
        Assert.Equal(0, LoopSpin.InUsePpm);
        var spins = new List<LoopSpin>();
        bool adaptive = LoopSpin.Adaptive;
        LoopSpin.Adaptive = false; // the start values, not what earlier tasks of this process were advised
        try
        {
            for (int i = 0; i < 10; i++)
            {
                LoopSpin spin = LoopSpin.Default(TimeSpan.FromMilliseconds(20));
                spin.Take(); // 200 µs of 20 ms = 1 % each: the budget is full
                spins.Add(spin);
            }

            Assert.Equal(LoopSpin.BudgetPpm, LoopSpin.InUsePpm);

            spins[0].Apply(200_019); // still 10,000 millionths: the share held covers it
            Assert.Equal(200_019, spins[0].Ns);
            Assert.Equal(LoopSpin.BudgetPpm, LoopSpin.InUsePpm);

            spins[0].Apply(199_990); // 9,999 millionths: one comes free
            Assert.Equal(199_990, spins[0].Ns);
            Assert.Equal(LoopSpin.BudgetPpm - 1, LoopSpin.InUsePpm);

            spins[1].Apply(200_050); // wants 10,002, gets the one left: 10,001 millionths of 20 ms
            Assert.Equal(200_020, spins[1].Ns);
            Assert.Equal(LoopSpin.BudgetPpm, LoopSpin.InUsePpm);

            spins[0].Apply(250_000); // nothing left: the spin stays as it was, not rounded to its share
            Assert.Equal(199_990, spins[0].Ns);
            Assert.Equal(LoopSpin.BudgetPpm, LoopSpin.InUsePpm);
        }
        finally
        {
            spins.ForEach(s => s.Return());
            LoopSpin.Adaptive = adaptive; // put back, not forced to true: a wrong default stays visible
        }

        Assert.Equal(0, LoopSpin.InUsePpm);
    }

    [Fact]
    public void Without_adaptation_a_default_spin_starts_at_one_percent_whatever_was_advised_before()
    {
        Assert.Equal(0, LoopSpin.InUsePpm);
        long saved = LoopSpin.LastAdviceNs;
        LoopSpin.LastAdviceNs = 80_000;
        bool adaptive = LoopSpin.Adaptive;
        LoopSpin.Adaptive = false;
        LoopSpin spin = LoopSpin.Default(TimeSpan.FromMilliseconds(20));
        try
        {
            spin.Take();
            Assert.Equal(200_000, spin.Ns); // 1 % of 20 ms, not the 80 µs last advised to a loop
        }
        finally
        {
            spin.Return();
            LoopSpin.Adaptive = adaptive; // put back, not forced to true: a wrong default stays visible
            LoopSpin.LastAdviceNs = saved;
        }

        Assert.Equal(0, LoopSpin.InUsePpm);
    }

    private static IEnumerable<bool> Forever()
    {
        while (true)
        {
            yield return true;
        }
    }

    /// <summary>Stops every task and waits for each: each ends as stopped from outside.</summary>
    private static void StopAll(List<DriveTask> tasks)
    {
        foreach (DriveTask t in tasks)
        {
            t.Stop();
        }

        foreach (DriveTask t in tasks)
        {
            Assert.Throws<DriveStoppedException>(() => t.Wait());
        }
    }
}
