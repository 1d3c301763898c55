using System.Runtime.InteropServices;
using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>What <see cref="MissionRunner"/> runs and how.</summary>
public sealed record MissionRunOptions
{
    /// <summary>The mission file; null runs the embedded default mission (the warehouse loop). Default null.</summary>
    public string? MissionPath { get; init; }

    /// <summary>
    /// Whether to run on a <see cref="VirtualClock"/>: as fast as the CPU allows and the same every
    /// run for a given seed. Default false: real time (<see cref="DriveClock.RealTime"/>).
    /// </summary>
    public bool VirtualTime { get; init; }

    /// <summary>Overrides the mission's vehicle seed (the noise of its sensors); null keeps the mission's. Default null.</summary>
    public int? Seed { get; init; }

    /// <summary>The folder for <c>trajectory.png</c>, <c>timing.png</c> and <c>run.jsonl</c>; created if missing. Default <c>out</c>.</summary>
    public string OutputDirectory { get; init; } = "out";

    /// <summary>How progress is shown while the mission runs. Default <see cref="ProgressMode.Plain"/>.</summary>
    public ProgressMode Progress { get; init; } = ProgressMode.Plain;

    /// <summary>The terminal's width in characters, for <see cref="ProgressMode.Live"/>. Default 120.</summary>
    public int TerminalWidth { get; init; } = 120;

    /// <summary>
    /// Cancelling it (Ctrl-C, SIGTERM) stops the vehicle first — the queue is stopped, the running
    /// DriveTask stops and the drives are zeroed, the rows not run are skipped — then the run ends as
    /// usual with what was recorded so far: <c>run.jsonl</c> (streamed while it ran) gets its end
    /// record, the pictures and the summary are written, and <see cref="MissionResult.ExitCode"/> is
    /// 128 + the signal's number (see <see cref="CancellationSignal"/>). Default: none.
    /// </summary>
    public CancellationToken Cancellation { get; init; }

    /// <summary>
    /// Asked once, when <see cref="Cancellation"/> fires: which signal cancelled it. It sets the exit
    /// code (128 + the signal's number: 130 for <see cref="PosixSignal.SIGINT"/>, 143 for
    /// <see cref="PosixSignal.SIGTERM"/>, 129 for SIGHUP, 131 for SIGQUIT) and the words of the summary
    /// and of <c>run.jsonl</c>'s end record. Default null: a cancellation counts as Ctrl-C (SIGINT, 130).
    /// </summary>
    public Func<PosixSignal>? CancellationSignal { get; init; }

    /// <summary>Watches the run live (a dashboard); null: nobody. Default null. See <see cref="MissionObserver"/>.</summary>
    public MissionObserver? Observer { get; init; }
}
