using System.Diagnostics;
using System.Globalization;
using System.Runtime.InteropServices;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// Runs a mission on a simulated vehicle — what <c>dotnet run --project src/Clumsy.Cli</c> (the <c>clumsy</c> tool) does:
/// reads and checks the mission file, builds the world (vehicle, obstacles with their times), queues
/// its rows on a <see cref="SimpleAgvInterface"/>, shows progress while they run and streams
/// <c>run.jsonl</c> meanwhile, then writes <c>trajectory.png</c> and <c>timing.png</c> and prints a
/// summary (rows, tick statistics).
/// </summary>
/// <remarks>
/// <para><b>Before anything moves.</b> The whole mission is parsed and checked and every movement
/// and condition constructed (so their own parameter checks run) before the first DriveTask starts
/// and before the output folder is touched; a bad mission throws <see cref="MissionException"/>. Then
/// the output folder is created and a probe file written in it and deleted, so that a folder the
/// files cannot be written to is refused (<see cref="IOException"/>) still before anything moves;
/// <c>run.jsonl</c> is created and its header record written then too.</para>
/// <para><b>Nothing lost.</b> <c>run.jsonl</c> is written while the mission runs (see
/// <see cref="RunLog"/>: a bounded channel to a writer thread, flushed every few hundred ms), so a
/// crash loses little. A cancellation (<see cref="MissionRunOptions.Cancellation"/>: Ctrl-C, SIGTERM)
/// stops the vehicle first (queue stopped, drives zeroed), then the rest of the ticks is flushed,
/// the pictures drawn, the end record and the summary written, in that order.</para>
/// <para><b>Time.</b> In real time the mission takes as long as it takes; in virtual time
/// (<see cref="MissionRunOptions.VirtualTime"/>) it runs as fast as the CPU allows, and the same seed
/// gives the same <c>run.jsonl</c> byte for byte but for the header's start time. The calling thread takes part in the virtual clock
/// for the length of <see cref="Run()"/>.</para>
/// <para><b>Threads.</b> One run per instance, on the calling thread; instances are independent (each
/// has its own clock and vehicle) and may run in parallel. Nothing ambient is changed:
/// <see cref="PilotBase.Default"/> is left alone.</para>
/// </remarks>
public sealed class MissionRunner
{
    /// <summary>How long the vehicle is left to come to rest after the last row, before the end pose is taken.</summary>
    private static readonly TimeSpan s_settle = TimeSpan.FromMilliseconds(300);

    /// <summary>How long the end of a run waits at most for the vehicle to come to rest.</summary>
    private static readonly TimeSpan s_restLimit = TimeSpan.FromSeconds(10);

    /// <summary>What to run.</summary>
    private readonly MissionRunOptions _options;

    /// <summary>Where progress and the summary go.</summary>
    private readonly TextWriter _output;

    /// <summary>The executor of the run, once it exists.</summary>
    private MissionExecutor? _executor;

    /// <summary>What <see cref="MissionRunOptions.Observer"/> was given, once the rows are queued.</summary>
    private MissionRunView? _view;

    /// <summary>Creates a runner.</summary>
    /// <param name="options">What to run and how.</param>
    /// <param name="output">Where progress and the summary go.</param>
    /// <exception cref="ArgumentNullException">An argument is null.</exception>
    public MissionRunner(MissionRunOptions options, TextWriter output)
    {
        ArgumentNullException.ThrowIfNull(options);
        ArgumentNullException.ThrowIfNull(output);
        _options = options;
        _output = output;
    }

    /// <summary>How many DriveTasks this runner has started (0 when the mission was refused).</summary>
    public int DriveTasksStarted => _executor?.Tasks.Count ?? 0;

    /// <summary>Runs a mission: see <see cref="Run()"/>.</summary>
    /// <param name="options">What to run and how.</param>
    /// <param name="output">Where progress and the summary go.</param>
    /// <returns>The outcome.</returns>
    /// <exception cref="MissionException">The mission file was refused; nothing moved and nothing was written.</exception>
    /// <exception cref="IOException">The output folder could not be created or written (before anything moved).</exception>
    /// <exception cref="UnauthorizedAccessException">The output folder may not be created (before anything moved).</exception>
    public static MissionResult Run(MissionRunOptions options, TextWriter output) => new MissionRunner(options, output).Run();

    /// <summary>Reads, checks and runs the mission, prints the summary and writes the output files.</summary>
    /// <returns>The outcome; <see cref="MissionResult.ExitCode"/> is 0 only when every row is Done.</returns>
    /// <exception cref="MissionException">The mission file was refused; nothing moved and nothing was written.</exception>
    /// <exception cref="IOException">The output folder could not be created or written (before anything moved).</exception>
    /// <exception cref="UnauthorizedAccessException">The output folder may not be created (before anything moved).</exception>
    /// <exception cref="InvalidOperationException">The runner has already run.</exception>
    public MissionResult Run()
    {
        if (_executor is not null)
        {
            throw new InvalidOperationException("A MissionRunner runs once; make a new one.");
        }

        Mission mission = _options.MissionPath is null ? MissionLoader.LoadDefault() : MissionLoader.LoadFile(_options.MissionPath);
        if (_options.Seed is int seed)
        {
            mission = mission with { Vehicle = mission.Vehicle with { Seed = seed } };
        }

        DriveClock clock = _options.VirtualTime ? DriveClock.CreateVirtual() : DriveClock.RealTime;
        var wall = Stopwatch.StartNew();
        PlannedPath plan;
        RunOutcome outcome;
        RunLog? log = null;
        try
        {
            using (clock.Participate("mission runner"))
            {
                using var vehicle = new SimulatedVehicle("agv", clock, mission.Vehicle);
                var recorder = new RunRecorder(vehicle, clock.Timestamp);
                _executor = new MissionExecutor(mission, vehicle, recorder);
                _executor.Validate();
                plan = new PlannedPath(mission); // after the checks: a movement's own check speaks first (src equals dst, …)
                PrepareOutputFolder(_options.OutputDirectory);
                log = OpenRunLog(mission, plan);
                recorder.StreamTo(log);
                WriteHeader(mission);
                try
                {
                    outcome = RunQueue(mission, vehicle, recorder, _executor);
                }
                finally
                {
                    // The observer (a dashboard) hears of the end while the vehicle is still there to read.
                    if (_view is not null)
                    {
                        _options.Observer?.Ended(_view);
                    }
                }

                recorder.EndStream();
            }

            wall.Stop();
            return Finish(mission, plan, log, outcome, wall.Elapsed);
        }
        finally
        {
            log?.Dispose(); // an exception on the way: the writer thread ends and the file is closed, without an end record
        }
    }

    /// <summary>
    /// The end of a run, once the vehicle is stopped: every tick streamed is flushed to run.jsonl, then
    /// the pictures are drawn, then run.jsonl gets its end record, then the summary is printed.
    /// </summary>
    private MissionResult Finish(Mission mission, PlannedPath plan, RunLog log, RunOutcome outcome, TimeSpan wall)
    {
        log.Drain();
        IReadOnlyList<DriveTask> tasks = _executor!.Tasks;
        TickSummary ticks = TickStatistics.Merge(tasks);
        TaskTicks[] perTask = [.. tasks.Select(t => new TaskTicks(t.Name, t.Statistics))];
        var files = new List<string>();
        var problems = new List<string>();
        if (log.Problem is { } lost)
        {
            problems.Add(lost);
        }

        // The pictures and the summary from the ticks kept in memory (every tick, even one the file had to drop).
        IReadOnlyList<TickSample> samples = outcome.Recorder.Ticks;
        double[] crossTrack = plan.CrossTracks(samples);
        WritePictures(mission, outcome, samples, ticks, crossTrack, files, problems);
        int exit = ExitCode(outcome, problems);
        string? signal = outcome.Signal is { } s ? SignalName(s) : null;
        int done = outcome.Rows.Count(r => r.State == QueueItemState.Done);
        string verdict = MissionSummary.Verdict(exit, outcome.Rows.Count, done, problems.Count > 0, signal);
        var end = new RunLogEnd(outcome.MissionTime, exit, verdict, signal, outcome.TimedOut, outcome.StopReason, outcome.Recorder.TickCount, outcome.Final, outcome.Zeroings, outcome.Rows, problems);
        if (log.WriteEnd(end))
        {
            files.Insert(0, log.Path);
        }
        else if (log.Problem is { } problem && !problems.Contains(problem))
        {
            problems.Insert(0, problem); // the end record itself could not be written
            exit = ExitCode(outcome, problems);
        }

        var result = new MissionResult(
            exit,
            mission.Name,
            outcome.Rows,
            ticks,
            perTask,
            outcome.MissionTime,
            outcome.EndPose,
            outcome.Interrupted || outcome.TimedOut,
            files);
        int worst = crossTrack.Length == 0 ? -1 : Array.IndexOf(crossTrack, crossTrack.MaxBy(Math.Abs));
        TickSample? worstTick = worst < 0 ? null : samples[worst];
        var facts = new SummaryFacts(wall, outcome.Recorder.TickCount, outcome.Odometer, outcome.Collided, outcome.MinClearance, outcome.StopReason, problems)
        {
            MaxCrossTrack = worst < 0 ? 0 : Math.Abs(crossTrack[worst]),
            MaxCrossTrackAt = worstTick,
            TicksWritten = log.TicksWritten,
            Dropped = log.Dropped,
            Signal = signal,
            Final = outcome.Final,
        };
        MissionSummary.Write(_output, mission, _options, result, facts);
        return result;
    }

    /// <summary>
    /// Creates the output folder and proves that files can be written in it by writing and deleting a
    /// probe file, so that a folder that exists but is read-only is refused now rather than when the
    /// mission has driven.
    /// </summary>
    /// <exception cref="IOException">The folder cannot be created, or no file can be written in it.</exception>
    /// <exception cref="UnauthorizedAccessException">The folder may not be created.</exception>
    private static void PrepareOutputFolder(string folder)
    {
        Directory.CreateDirectory(folder);
        string probe = Path.Combine(folder, string.Create(CultureInfo.InvariantCulture, $".clumsy-write-probe-{Environment.ProcessId}-{Guid.NewGuid():N}"));
        try
        {
            using (var stream = new FileStream(probe, FileMode.CreateNew, FileAccess.Write, FileShare.None, bufferSize: 1, FileOptions.DeleteOnClose))
            {
                stream.WriteByte(0);
                stream.Flush(flushToDisk: true);
            }
        }
        catch (Exception ex) when (ex is IOException or UnauthorizedAccessException)
        {
            throw new IOException($"no file can be written in it ({ex.Message.TrimEnd('.')})", ex);
        }
    }

    /// <summary>Creates run.jsonl with its header record; the writer thread runs from here on.</summary>
    /// <exception cref="IOException">The file cannot be created (before anything moved).</exception>
    private RunLog OpenRunLog(Mission mission, PlannedPath plan)
    {
        string path = Path.Combine(_options.OutputDirectory, "run.jsonl");
        var header = new RunLogHeader(mission.Name, mission.Source, mission.Vehicle.Seed, _options.VirtualTime, DateTimeOffset.UtcNow, mission.TimeLimitMs, mission.Rows.Count);
        try
        {
            return RunLog.Open(path, header, plan, waitWhenFull: _options.VirtualTime);
        }
        catch (Exception ex) when (ex is IOException or UnauthorizedAccessException)
        {
            throw new IOException($"{path} cannot be created ({ex.Message.TrimEnd('.')})", ex);
        }
    }

    /// <summary>0 every row Done and every file written; 128 + the signal when interrupted; 1 otherwise.</summary>
    private static int ExitCode(RunOutcome outcome, List<string> problems) =>
        outcome.Signal is { } signal ? 128 + SignalNumber(signal)
        : outcome.Rows.All(r => r.State == QueueItemState.Done) && problems.Count == 0 ? 0 : 1;

    /// <summary>The POSIX number of a signal (PosixSignal's named values are not the numbers).</summary>
    private static int SignalNumber(PosixSignal signal) => signal switch
    {
        PosixSignal.SIGHUP => 1,
        PosixSignal.SIGINT => 2,
        PosixSignal.SIGQUIT => 3,
        PosixSignal.SIGTERM => 15,
        _ when (int)signal > 0 => (int)signal, // a raw signal number
        _ => 2,
    };

    private static string SignalName(PosixSignal signal) => (int)signal > 0
        ? string.Create(CultureInfo.InvariantCulture, $"signal {(int)signal}")
        : signal.ToString();

    private void WriteHeader(Mission mission)
    {
        string time = _options.VirtualTime ? "virtual time (as fast as possible)" : "real time";
        _output.WriteLine(string.Create(
            CultureInfo.InvariantCulture,
            $"Mission '{mission.Name}' from {mission.Source}: {Count(mission.Rows.Count, "row")}, {Count(mission.Obstacles.Count, "obstacle")}; {time}, seed {mission.Vehicle.Seed}; output to {_options.OutputDirectory}"));
        if (mission.Description is { } description)
        {
            _output.WriteLine("  " + description);
        }

        _output.Flush();
    }

    private static string Count(int n, string what) => string.Create(CultureInfo.InvariantCulture, $"{n} {what}{(n == 1 ? string.Empty : "s")}");

    /// <summary>Queues the rows, waits for them (or the time limit, or Ctrl-C), lets the vehicle come to rest.</summary>
    private RunOutcome RunQueue(Mission mission, SimulatedVehicle vehicle, RunRecorder recorder, MissionExecutor executor)
    {
        DriveClock clock = vehicle.Clock;
        long t0 = recorder.StartTimestamp;
        ClockSignal allEnded = clock.CreateSignal();
        int lastRow = mission.Rows.Count - 1;
        bool interrupted = false;
        PosixSignal? signal = null;
        bool timedOut = false;
        string? stopReason = null;
        IReadOnlyList<QueueRowInfo> info;
        using (var queue = new SimpleAgvInterface(vehicle))
        using (var progress = new ProgressReporter(_output, _options.Progress, vehicle, executor, t0, mission.Rows.Count, _options.TerminalWidth))
        {
            queue.Changed += progress.OnQueueChanged;
            queue.Changed += (_, e) =>
            {
                bool rowEnded = e.ActionIndex < 0 && e.State is QueueItemState.Done or QueueItemState.Failed or QueueItemState.Skipped;
                if (rowEnded && (e.Row.Index == lastRow || e.Row.SafetyStop is not null))
                {
                    allEnded.Set(); // the last row ended, or a safety stop halted the queue
                }
            };

            using (var obstacles = new ObstacleScheduler(vehicle, mission.Obstacles, t0, progress.Line))
            {
                foreach (RowSpec row in mission.Rows)
                {
                    queue.Queue(row.Name, executor.BuildRow(row));
                }

                if (_options.Observer is { } observer)
                {
                    _view = new MissionRunView(mission, vehicle, queue, executor, t0);
                    observer.Started(_view);
                }

                // Registered after the rows are queued: a stop skips every row not run yet (rows queued after a stop would run).
                using (_options.Cancellation.Register(() =>
                {
                    // The vehicle first: the queue stops the running DriveTask, which zeroes the drives, before anything is written.
                    PosixSignal? by = _options.CancellationSignal?.Invoke();
                    signal = by ?? PosixSignal.SIGINT;
                    interrupted = true;
                    stopReason = by switch
                    {
                        null => "interrupted (Ctrl-C)",
                        PosixSignal.SIGINT => "interrupted (SIGINT, Ctrl-C)",
                        { } other => $"interrupted ({SignalName(other)})",
                    };
                    queue.Stop(stopReason);
                    progress.Line(clock.Timestamp - t0, stopReason + ": queue stopped (drives zeroed); writing the files");
                }))
                {
                    long deadline = t0 + DriveClock.ToNanoseconds(TimeSpan.FromMilliseconds(mission.TimeLimitMs));
                    if (!clock.WaitUntil(deadline, allEnded))
                    {
                        timedOut = true;
                        stopReason = string.Create(CultureInfo.InvariantCulture, $"the mission's time limit of {mission.TimeLimitMs / 1000:0.#} s was reached");
                        progress.Line(clock.Timestamp - t0, stopReason + ": stopping the queue (drives zeroed)");
                        queue.Stop(stopReason);
                    }

                    queue.WaitIdle();
                    if (queue.HaltedBy is { SafetyStop: { } why } halted)
                    {
                        // The vehicle does not move on by itself after a safety stop: the mission ends here.
                        stopReason = $"the queue halted after a safety stop ({why}) in row {halted.Index} '{halted.Name}'";
                        progress.Line(clock.Timestamp - t0, stopReason + ": the rows after it are not run");
                        queue.Stop(stopReason);
                    }
                }

                executor.Finished();
                if (!interrupted)
                {
                    // The summary's end pose, odometer and closest approach are those of a vehicle at rest:
                    // one still braking from a stop (an obstacle, a failed row) is waited for, within bounds.
                    long restBy = clock.Timestamp + DriveClock.ToNanoseconds(s_restLimit);
                    clock.Sleep(s_settle);
                    while (vehicle.ActualSpeed != 0 && clock.Timestamp < restBy)
                    {
                        clock.Sleep(s_settle);
                    }
                }
            }

            info = queue.queueInfo;
        }

        // The queue is stopped and idle: the drives are zeroed (the summary and run.jsonl's end record show it).
        SimulatedVehicleState final = vehicle.Snapshot();
        long zeroings = vehicle.Zeroings;

        RowResult[] rows =
        [
            .. info.Select(r => new RowResult(
                r.Index,
                r.Name,
                r.State,
                r.Duration,
                r.stopped_reason,
                r.exception,
                r.ActionStates,
                [.. Enumerable.Range(0, r.Actions.Count).SelectMany(a => executor.NotesOf(r.Index, a).Select(n => $"action {a}: {n}"))])),
        ];
        return new RunOutcome(
            rows,
            DriveClock.ToTimeSpan(clock.Timestamp - t0),
            vehicle.TruePose,
            vehicle.Odometer,
            vehicle.Collided,
            vehicle.MinObstacleClearance,
            interrupted ? signal : null,
            timedOut,
            stopReason,
            final,
            zeroings,
            recorder);
    }

    /// <summary>Writes trajectory.png and timing.png (from the ticks kept in memory); adds to <paramref name="problems"/> a file that could not be written.</summary>
    private void WritePictures(Mission mission, RunOutcome outcome, IReadOnlyList<TickSample> samples, TickSummary ticks, double[] crossTrack, List<string> files, List<string> problems)
    {
        IReadOnlyList<StopMarker> stops = outcome.Recorder.Stops;
        Write("trajectory.png", path => MissionPlots.Trajectory(path, mission, samples, stops, outcome.EndPose, crossTrack));
        Write("timing.png", path => MissionPlots.Timing(path, mission, ticks, _options.VirtualTime));

        void Write(string name, Action<string> write)
        {
            string path = Path.Combine(_options.OutputDirectory, name);
            try
            {
                write(path);
                files.Add(path);
            }
#pragma warning disable CA1031 // One file that cannot be written (a missing native plotting library, a full disk) must not lose the others or the summary.
            catch (Exception ex)
#pragma warning restore CA1031
            {
                problems.Add($"{path} could not be written: {ex.GetType().Name}: {ex.Message}");
            }
        }
    }

    /// <summary>What the queue run produced.</summary>
    private sealed record RunOutcome(
        IReadOnlyList<RowResult> Rows,
        TimeSpan MissionTime,
        Pose EndPose,
        double Odometer,
        bool Collided,
        double MinClearance,
        PosixSignal? Signal,
        bool TimedOut,
        string? StopReason,
        SimulatedVehicleState Final,
        long Zeroings,
        RunRecorder Recorder)
    {
        /// <summary>Whether a cancellation (Ctrl-C, SIGTERM) ended it.</summary>
        public bool Interrupted => Signal is not null;
    }
}
