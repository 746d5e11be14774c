-- Drives Neovim's built-in LSP client (vim.lsp, Neovim 0.7 and later)
-- against `rayshade lsp`, headless, and writes what it got as JSON.
--
--   RAYSHADE_BIN=target/release/rayshade RAYSHADE_SCENE=/abs/scene.ray \
--   RAYSHADE_OUT=/abs/out.json nvim --headless -u NONE -c 'luafile tests/clients/nvim_lsp.lua'
--
-- It opens the scene, waits for the diagnostics, then asks for hover,
-- definition, references, document symbols, completion, a code action
-- (applied with the client's own workspace-edit code) and formatting
-- (applied by the client), and quits. tests/lsp.rs checks the JSON.
-- Positions are 0-based (LSP); the scene is the one tests/lsp.rs writes.

local bin = os.getenv("RAYSHADE_BIN")
local scene = os.getenv("RAYSHADE_SCENE")
local out_path = os.getenv("RAYSHADE_OUT")
local result = { nvim = tostring(vim.version().major) .. "." .. tostring(vim.version().minor), problems = {} }

local function problem(text)
  table.insert(result.problems, text)
end

local function finish()
  local file = io.open(out_path, "w")
  file:write(vim.fn.json_encode(result))
  file:close()
  vim.cmd("qall!")
end

local ok, err = pcall(function()
  vim.cmd("edit " .. vim.fn.fnameescape(scene))
  local bufnr = vim.api.nvim_get_current_buf()
  local uri = vim.uri_from_bufnr(bufnr)
  -- As a completion plugin with a snippet engine (nvim-cmp) sets it up;
  -- without one Neovim asks for plain words, and gets them.
  local capabilities = vim.lsp.protocol.make_client_capabilities()
  capabilities.textDocument.completion.completionItem.snippetSupport = true
  local client_id = vim.lsp.start_client({
    name = "rayshade",
    cmd = { bin, "lsp" },
    root_dir = vim.fn.fnamemodify(scene, ":h"),
    capabilities = capabilities,
  })
  if not client_id then
    problem("the client did not start")
    return
  end
  vim.lsp.buf_attach_client(bufnr, client_id)

  -- The front end's findings come first, lint's after them: wait for
  -- RS201 (the scene's two identical spheres), a lint rule's.
  local function has_lint()
    for _, d in ipairs(vim.diagnostic.get(bufnr)) do
      local lsp = (d.user_data or {}).lsp or {}
      if (lsp.code or d.code) == "RS201" then
        return true
      end
    end
    return false
  end
  local got = vim.wait(60000, has_lint, 20)
  if not got then
    problem("no lint diagnostics within 60 s")
  end
  result.diagnostics = {}
  for _, d in ipairs(vim.diagnostic.get(bufnr)) do
    local lsp = (d.user_data or {}).lsp or {}
    table.insert(result.diagnostics, {
      code = lsp.code or d.code,
      line = d.lnum,
      col = d.col,
      severity = d.severity,
      message = d.message,
    })
  end

  local function at(line, character)
    return { textDocument = { uri = uri }, position = { line = line, character = character } }
  end
  -- The one client's answer to a request, or nil (and a problem noted).
  local function ask(name, method, params)
    local answers = vim.lsp.buf_request_sync(bufnr, method, params, 30000)
    local answer = answers and answers[client_id]
    if not answer then
      problem(name .. ": no answer")
      return nil
    end
    if answer.err then
      problem(name .. ": " .. vim.inspect(answer.err))
      return nil
    end
    return answer.result
  end

  local hover = ask("hover", "textDocument/hover", at(10, 2))
  result.hover_keyword = hover and hover.contents and hover.contents.value
  hover = ask("hover", "textDocument/hover", at(8, 8))
  result.hover_object = hover and hover.contents and hover.contents.value

  result.definition = ask("definition", "textDocument/definition", at(12, 5))

  local params = at(5, 9)
  params.context = { includeDeclaration = true }
  result.references = ask("references", "textDocument/references", params)

  local symbols = ask("symbols", "textDocument/documentSymbol", { textDocument = { uri = uri } })
  result.symbols = {}
  for _, s in ipairs(symbols or {}) do
    table.insert(result.symbols, s.name)
  end

  local completion = ask("completion", "textDocument/completion", at(11, 7))
  local items = completion and (completion.items or completion) or {}
  table.sort(items, function(a, b)
    return (a.sortText or a.label) < (b.sortText or b.label)
  end)
  result.completion = {}
  for i = 1, math.min(3, #items) do
    table.insert(result.completion, items[i].label)
  end
  for _, item in ipairs(items) do
    if item.label == "sphere" then
      result.completion_snippet = item.insertText
    end
  end

  -- The code action on the `//` comment's line, applied by the client.
  local actions = ask("codeAction", "textDocument/codeAction", {
    textDocument = { uri = uri },
    range = { start = { line = 12, character = 0 }, ["end"] = { line = 12, character = 0 } },
    context = { diagnostics = {} },
  })
  result.code_actions = {}
  for _, a in ipairs(actions or {}) do
    table.insert(result.code_actions, a.title)
  end
  if actions and actions[1] and actions[1].edit then
    local client = vim.lsp.get_client_by_id(client_id)
    vim.lsp.util.apply_workspace_edit(actions[1].edit, client.offset_encoding or "utf-16")
    result.after_action = vim.api.nvim_buf_get_lines(bufnr, 12, 13, false)[1]
  end

  -- Formatting, applied by the client (0.7's name for it; 0.8 has format).
  if vim.lsp.buf.format then
    vim.lsp.buf.format({ timeout_ms = 30000 })
  else
    vim.lsp.buf.formatting_sync(nil, 30000)
  end
  result.formatted = table.concat(vim.api.nvim_buf_get_lines(bufnr, 0, -1, false), "\n")
end)
if not ok then
  problem("error: " .. tostring(err))
end
finish()
