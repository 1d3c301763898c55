using System.Diagnostics;
using Xunit.Abstractions;
using static Clumsy.Serial.Tests.TestSupport;

namespace Clumsy.Serial.Tests;

/// <summary>
/// The case the controller's timeout exists for: the Clumsy process dies (kill -9) while the motor
/// runs. The sample program drives the simulated controller through a pty pair with keep-alives,
/// the test kills it, and the controller must stop the motor within its own timeout.
/// </summary>
[Collection(PtyTests.Name)]
public sealed class KilledProcessTests(ITestOutputHelper output) : IDisposable
{
    private static readonly TimeSpan ControllerTimeout = TimeSpan.FromMilliseconds(100);

    /// <summary>What the stop may lag the timeout by: the timer thread's wake-up on a loaded VM.</summary>
    private static readonly TimeSpan Margin = TimeSpan.FromMilliseconds(300);

    private readonly PtyPair _pty = PtyPair.Start();

    public void Dispose() => _pty.Dispose();

    [Fact]
    public void A_killed_process_stops_the_motor_within_the_controller_timeout()
    {
        using var sim = new SimulatedMotorController(_pty.B, options: new SimulatedMotorControllerOptions { Timeout = ControllerTimeout });
        long keepAlives = 0;
        sim.LineReceived += (_, e) =>
        {
            if (e.Frame is { Kind: MotorFrameKind.KeepAlive })
            {
                Interlocked.Increment(ref keepAlives);
            }
        };

        string dll = Path.Combine(AppContext.BaseDirectory, "SerialVehicle.dll");
        Assert.True(File.Exists(dll), $"{dll} was not built beside the tests");
        var psi = new ProcessStartInfo("dotnet")
        {
            RedirectStandardOutput = true,
            RedirectStandardError = true,
            UseShellExecute = false,
        };
        // The pilot's own watchdog is not under test here: 5 s, so a cold start on a loaded VM is not stopped.
        foreach (string arg in new[] { dll, _pty.A, "300", "60", "115200", "5000" })
        {
            psi.ArgumentList.Add(arg);
        }

        using var child = Process.Start(psi) ?? throw new InvalidOperationException("the vehicle process did not start");
        var stderr = new System.Text.StringBuilder();
        child.ErrorDataReceived += (_, e) =>
        {
            lock (stderr)
            {
                stderr.AppendLine(e.Data);
            }
        };
        using var driving = new ManualResetEventSlim();
        child.OutputDataReceived += (_, e) =>
        {
            if (e.Data == "driving")
            {
                driving.Set();
            }
        };
        child.BeginOutputReadLine();
        child.BeginErrorReadLine();
        try
        {
            long startedAt = Stopwatch.GetTimestamp();
            while (!driving.Wait(100) && !child.HasExited && Stopwatch.GetElapsedTime(startedAt) < TimeSpan.FromSeconds(60))
            {
            }

            Assert.True(driving.IsSet, $"the vehicle process did not start driving within 60 s (exited: {child.HasExited}); stderr:\n{stderr}");
            Assert.True(sim.WaitUntil(s => s.Speed == 300, Patience), "the set-point did not arrive");

            // Let it run on keep-alives for a while (it rewrites its command every 25 cycles), then
            // kill it at a moment the motor runs. A starved host may have let the timeout fire
            // before (the motor then stopped until the next write): logged, not an error.
            Assert.True(sim.WaitUntil(_ => Interlocked.Read(ref keepAlives) >= 25, Patience), $"{keepAlives} keep-alives");
            Assert.True(sim.WaitUntil(s => s.Speed == 300 && !s.StoppedByTimeout, Patience), "the motor did not run");
            long timeoutsBefore = sim.State.Timeouts;
            long killedAt = Stopwatch.GetTimestamp();
            child.Kill(); // SIGKILL: no finally, no Dispose, no last zero — only the controller's timeout
            Assert.True(child.WaitForExit(10_000));

            Assert.True(sim.WaitForTimeoutStop(Patience), "the motor did not stop by timeout");
            SimulatedMotorState s = sim.State;
            output.WriteLine($"killed after {keepAlives} keep-alives ({timeoutsBefore} timeouts before the kill: the starting or a starved host); last frame {Ms(killedAt, s.LastFrameTimestamp):0.000} ms from the kill; "
                + $"stop {Ms(killedAt, s.StoppedTimestamp):0.000} ms after the kill, {s.SilenceBeforeStop.TotalMilliseconds:0.000} ms after the last frame "
                + $"(timeout {ControllerTimeout.TotalMilliseconds} ms, margin {Margin.TotalMilliseconds} ms)");
            Assert.Equal((0, MotorStopCause.Timeout), (s.Speed, s.StopCause));
            Assert.True(s.StoppedTimestamp > killedAt, "the motor stopped before the process was killed: the keep-alives did not hold it");
            Assert.InRange(s.SilenceBeforeStop, ControllerTimeout, ControllerTimeout + Margin);
        }
        finally
        {
            if (!child.HasExited)
            {
                child.Kill();
                child.WaitForExit(10_000);
            }
        }
    }
}
