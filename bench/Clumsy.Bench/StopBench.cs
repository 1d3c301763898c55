using ClumsyCore;

namespace Clumsy.Bench;

/// <summary>One stop-reaction measurement series.</summary>
/// <param name="Name">What was measured.</param>
/// <param name="Samples">Reaction times in ns (empty when pending).</param>
/// <param name="Note">How it was measured, or why it is pending.</param>
/// <param name="Failures">Repetitions that did not end as expected.</param>
/// <param name="Design">How the task ran: on its own threads (the default) or on a shared scheduler.</param>
internal sealed record StopSeries(string Name, Distribution Samples, string Note, int Failures, string Design = StopBench.DedicatedDesign);

/// <summary>Section 3: how fast a DriveTask on the real-time clock reacts to a stop.</summary>
internal static class StopBench
{
    private static readonly TimeSpan s_period = TimeSpan.FromMilliseconds(20);

    /// <summary>The design label of the default rows: each DriveTask on its own thread.</summary>
    public const string DedicatedDesign = "dedicated threads";

    /// <summary>The design label of the rows measured on a shared scheduler.</summary>
    public const string SharedDesign = "shared scheduler, 1 worker";

    public static List<StopSeries> Run(BenchOptions o)
    {
        var rng = new Random(5);
        int reps = o.StopRepetitions;
        DriveClock clock = DriveClock.RealTime;
        var options = new DriveTaskOptions { Clock = clock, Interval = s_period, Name = "stop-bench" };
        var list = new List<StopSeries>();

        // The default design: (a) DoUntil, (b) stopToken, (c) the watchdog, as before.
        Warm(options, clock);
        list.Add(MeasureDoUntil(reps, rng, clock, options, DedicatedDesign));
        list.Add(MeasureStopToken(reps, rng, clock, options, DedicatedDesign));

        // (c) The watchdog: a movement's MoveNext() stalls; SecurityCheck must zero the drives once the
        // last completed cycle is DriveTaskTimeout old. Measured from that last completed cycle
        // (task.LastCycleTimestamp, read before the stall is released) to the moment Zero() is called.
        list.Add(RunWatchdog(reps, rng, clock));

        // The same (a) and (b) for a task on a shared scheduler (one worker, real-time clock), with the
        // same sequence of random delays as the dedicated rows. The watchdog is not measured there: a
        // stalled MoveNext() on a shared worker holds up every task on it (see DriveTaskScheduler).
        using (DriveTaskScheduler scheduler = DriveTaskScheduler.Create(clock, 1, "stop-bench-shared"))
        {
            var shared = new DriveTaskOptions { Clock = clock, Interval = s_period, Name = "stop-bench-shared", Scheduler = scheduler };
            var rngShared = new Random(5);
            Warm(shared, clock);
            list.Add(MeasureDoUntil(reps, rngShared, clock, shared, SharedDesign));
            list.Add(MeasureStopToken(reps, rngShared, clock, shared, SharedDesign));
        }

        return list;
    }

    private static void Warm(DriveTaskOptions options, DriveClock clock)
    {
        for (int i = 0; i < 3; i++)
        {
            var w = DriveTask.WaitDriveTaskBegin(Forever(), options);
            w.DoUntil(FireAfter(1, new Stamp(), clock));
            w.Wait();
        }
    }

    /// <summary>
    /// (a) A DoUntil condition yields true: from the timestamp taken in the condition just before
    /// <c>yield return true</c> to Wait() returning on the caller's thread.
    /// </summary>
    private static StopSeries MeasureDoUntil(int reps, Random rng, DriveClock clock, DriveTaskOptions options, string design)
    {
        Console.Write($"[stop] DoUntil condition → Wait() returns ({design}), {reps} repetitions started ... ");
        var cond = new List<long>(reps);
        int condFailures = 0;
        for (int i = 0; i < reps; i++)
        {
            var stamp = new Stamp();
            DriveTask task = DriveTask.WaitDriveTaskBegin(Forever(), options);
            int id = task.DoUntil(FireAfter(rng.Next(1, 5), stamp, clock));
            int result = task.Wait();
            long end = clock.Timestamp;
            if (result != id || stamp.At == 0)
            {
                condFailures++;
                continue;
            }

            cond.Add(end - stamp.At);
        }

        var condDist = new Distribution(cond);
        Console.WriteLine(Fmt.Inv($"finished: p50 {Fmt.Us(condDist.Percentile(0.5))} µs, p99 {Fmt.Us(condDist.Percentile(0.99))} µs, max {Fmt.Us(condDist.Max)} µs"));
        return new StopSeries(
            "DoUntil condition yields true → Wait() returns",
            condDist,
            "20 ms task, no-op movement; the condition yields false 1–4 times, then stamps the time and yields true; the caller is blocked in Wait()",
            condFailures,
            design);
    }

    /// <summary>(b) stopToken set by another thread while the caller is blocked in Wait().</summary>
    private static StopSeries MeasureStopToken(int reps, Random rng, DriveClock clock, DriveTaskOptions options, string design)
    {
        Console.Write($"[stop] stopToken = true → Wait() returns ({design}), {reps} repetitions started ... ");
        var tok = new List<long>(reps);
        int tokFailures = 0;
        for (int i = 0; i < reps; i++)
        {
            DriveTask task = DriveTask.WaitDriveTaskBegin(Forever(), options);
            int delayMs = rng.Next(10, 50);
            long setAt = 0;
            var setter = new Thread(() =>
            {
                Thread.Sleep(delayMs);
                Volatile.Write(ref setAt, clock.Timestamp);
                task.stopToken = true;
            })
            {
                IsBackground = true,
                Name = "stop-setter",
            };
            setter.Start();
            bool threw = false;
            try
            {
                task.Wait();
            }
            catch (DriveStoppedException)
            {
                threw = true;
            }

            long end = clock.Timestamp;
            setter.Join();
            if (!threw)
            {
                tokFailures++;
                continue;
            }

            tok.Add(end - Volatile.Read(ref setAt));
        }

        var tokDist = new Distribution(tok);
        Console.WriteLine(Fmt.Inv($"finished: p50 {Fmt.Us(tokDist.Percentile(0.5))} µs, p99 {Fmt.Us(tokDist.Percentile(0.99))} µs, max {Fmt.Us(tokDist.Max)} µs"));
        return new StopSeries(
            "stopToken = true (other thread) → Wait() returns (throws DriveStoppedException)",
            tokDist,
            "20 ms task, no-op movement; a second thread sleeps 10–49 ms, stamps the time and sets stopToken while the caller is blocked in Wait()",
            tokFailures,
            design);
    }

    /// <summary>The watchdog timeout the bench gives its pilot (shorter than the default 300 ms, so 200 repetitions stay short).</summary>
    private static readonly TimeSpan s_watchdogTimeout = TimeSpan.FromMilliseconds(60);

    private static StopSeries RunWatchdog(int reps, Random rng, DriveClock clock)
    {
        Console.Write($"[stop] watchdog: stalled MoveNext → drives zeroed, {reps} repetitions started ... ");
        var samples = new List<long>(reps);
        int failures = 0;
        PilotBase? previous = PilotBase.Default;
        using var pilot = new BenchPilot(clock);
        var writer = new ZeroRecorder(clock);
        pilot.RegisterWriter(writer);
        pilot.Timeout = s_watchdogTimeout;
        long timeoutNs = DriveClock.ToNanoseconds(s_watchdogTimeout);
        PilotBase.Default = pilot;
        try
        {
            for (int i = -2; i < reps; i++)
            {
                using var release = new ManualResetEventSlim();
                writer.Arm();
                DriveTask task = DriveTask.WaitDriveTaskBegin(StallAfter(rng.Next(1, 5), release), new DriveTaskOptions { Clock = clock, Interval = s_period, Name = "watchdog-bench" });
                bool zeroed = writer.Zeroed.Wait(TimeSpan.FromSeconds(5));
                long lastCycle = task.LastCycleTimestamp;
                long zeroAt = writer.ZeroedAt;
                release.Set();
                bool stoppedByWatchdog = false;
                try
                {
                    task.Wait();
                }
                catch (DriveStoppedException ex)
                {
                    stoppedByWatchdog = ex.Reason == StopReason.Watchdog;
                }

                if (i < 0)
                {
                    continue; // warm-up
                }

                if (!zeroed || !stoppedByWatchdog)
                {
                    failures++;
                    continue;
                }

                samples.Add(zeroAt - lastCycle);
            }
        }
        finally
        {
            PilotBase.Default = previous;
        }

        var all = new Distribution(samples);
        var beyond = new Distribution(samples.Select(x => x - timeoutNs));
        Console.WriteLine(Fmt.Inv($"finished: p50 {Fmt.Us(all.Percentile(0.5))} µs, p99 {Fmt.Us(all.Percentile(0.99))} µs (timeout {s_watchdogTimeout.TotalMilliseconds:0} ms; beyond it p99 {Fmt.Us(beyond.Percentile(0.99))} µs)"));
        return new StopSeries(
            "watchdog: stalled MoveNext's last completed cycle → drives zeroed, minus the timeout",
            beyond,
            Fmt.Inv($"a pilot (`PilotBase`, real-time clock) with Timeout = {s_watchdogTimeout.TotalMilliseconds:0} ms; the movement ticks 1–4 times, then blocks in MoveNext(); measured from task.LastCycleTimestamp to the writer's Zero() call, minus the timeout (with it: p50 {Fmt.Us(all.Percentile(0.5))} µs, p99 {Fmt.Us(all.Percentile(0.99))} µs, max {Fmt.Us(all.Max)} µs)"),
            failures);
    }

    /// <summary>A movement that ticks <paramref name="ticks"/> times, then blocks in MoveNext() until released.</summary>
    private static IEnumerable<bool> StallAfter(int ticks, ManualResetEventSlim release)
    {
        for (int i = 0; i < ticks; i++)
        {
            yield return true;
        }

        release.Wait();
        yield return true;
    }

    /// <summary>A movement that never ends by itself.</summary>
    private static IEnumerable<bool> Forever()
    {
        while (true)
        {
            yield return true;
        }
    }

    /// <summary>A condition that yields false <paramref name="polls"/> times, then stamps the time and yields true.</summary>
    private static IEnumerable<bool> FireAfter(int polls, Stamp stamp, DriveClock clock)
    {
        for (int i = 0; i < polls; i++)
        {
            yield return false;
        }

        stamp.At = clock.Timestamp;
        yield return true;
    }

    /// <summary>A vehicle with nothing but the bench's drive output.</summary>
    private sealed class BenchPilot(DriveClock clock) : PilotBase("bench-pilot", clock)
    {
        public override Pose ReadPose() => new(0, 0, 0, Clock.Timestamp);

        public override ObstacleReading ReadObstacle() => new(double.PositiveInfinity, Clock.Timestamp, Valid: false);
    }

    /// <summary>A drive output that records when it was first zeroed after <see cref="Arm"/>.</summary>
    private sealed class ZeroRecorder(DriveClock clock) : IDriveWriter
    {
        private long _zeroedAt;

        public string Name => "bench-drive";

        public bool IsZero => true;

        public long LastWriteTimestamp => 0;

        public ManualResetEventSlim Zeroed { get; } = new();

        public long ZeroedAt => Volatile.Read(ref _zeroedAt);

        public void Arm()
        {
            Volatile.Write(ref _zeroedAt, 0);
            Zeroed.Reset();
        }

        public void Zero()
        {
            long now = clock.Timestamp;
            if (Interlocked.CompareExchange(ref _zeroedAt, now, 0) == 0)
            {
                Zeroed.Set();
            }
        }
    }

    /// <summary>A timestamp written by a condition and read by the caller after Wait().</summary>
    private sealed class Stamp
    {
        private long _at;

        public long At
        {
            get => Volatile.Read(ref _at);
            set => Volatile.Write(ref _at, value);
        }
    }
}
